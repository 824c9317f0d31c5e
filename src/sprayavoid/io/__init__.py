"""Files: atomic writes (:mod:`.files`) and tables and JSON (:mod:`.tables`). The lowest layer:
it imports nothing else of the package."""
