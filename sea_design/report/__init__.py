"""The design report: ``report.html``, one self-contained page per design.

:func:`render_report` / :func:`write_report` turn a
:class:`~sea_design.pipeline.DesignRun` into a page that a reviewer can open
and trust: the actuator and demands, every gain set, the torque Bode (log
frequency axis, the demanded bandwidth marked), the step, the impedance with
the ±90° lines, every certificate in words, the paper discrepancies that apply,
the warnings that need action, the written files with their sha256, and the
exact command and versions that reproduce it. Content is read generically off
the summary (:mod:`sea_design.report.content`), so certificates and gain sets
that other parts of the package add appear without a template change.
"""

from __future__ import annotations

from .content import (
    CertificateRecord,
    Headline,
    Warning_,
    alpha_max_view,
    certificate_views,
    deployed_view,
    design_warnings,
    headline,
    reproduce_command,
    versions,
)
from .discrepancies import DISCREPANCIES, Discrepancy, applicable_discrepancies
from .figures import Figure, data_uri, design_figures, svg_text
from .html import REPORT_NAME, TEMPLATE_DIR, html_environment, render_report, write_report

__all__ = [
    "REPORT_NAME",
    "TEMPLATE_DIR",
    "render_report",
    "write_report",
    "html_environment",
    "CertificateRecord",
    "Headline",
    "Warning_",
    "certificate_views",
    "deployed_view",
    "alpha_max_view",
    "headline",
    "design_warnings",
    "reproduce_command",
    "versions",
    "Discrepancy",
    "DISCREPANCIES",
    "applicable_discrepancies",
    "Figure",
    "svg_text",
    "data_uri",
    "design_figures",
]
