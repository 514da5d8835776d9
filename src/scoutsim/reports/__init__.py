"""Reports: tables and thesis-style plots of stored experiments, and one HTML page."""

from scoutsim.reports.report import build_report

__all__ = ["build_report"]
