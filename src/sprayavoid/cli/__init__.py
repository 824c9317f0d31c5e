"""Command-line interface: ``sprayavoid <group> <command>``; one module per command group."""
