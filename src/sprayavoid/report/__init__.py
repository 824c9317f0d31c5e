"""Reports: tables and figures made from saved results only (STYLE: compute first, plot separately)."""
