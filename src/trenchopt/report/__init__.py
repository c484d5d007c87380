"""Reports: text tables, plots and documents. Reads results; never solves anything."""
