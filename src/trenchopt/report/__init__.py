"""Reports: text tables, plots and documents (HTML, Markdown with PNGs, PDF, CSV, JSON).
Reads results; never solves anything. Light to import: matplotlib loads when a figure is drawn."""
from .files import build_report, write_report

__all__ = ["build_report", "write_report"]
