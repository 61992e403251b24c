"""The seed paper's study (Oprea et al., Appl. Sci. 2025, 15, 11769), apart from the general core.

* `compare` -- its §3.4 criteria for each treatment on one case (`stickslip compare`);
* `reproduce` -- its Figures 2-8, its η and C studies and a report (`stickslip reproduce`);
* `figures` -- the figures themselves; `report` -- the report's rendering (Jinja2 template);
* `equations` -- its printed stick forces (Eq. 7-10), for comparison with the consistent ones.
"""

from .compare import C_STUDY, ETA_STUDY, SEED_CASE, Comparison, Row, compare
from .equations import seed_printed_stick_forces
from .reproduce import Reproduction, fig8_summary, reproduce

__all__ = ["compare", "reproduce", "Comparison", "Row", "Reproduction", "SEED_CASE",
           "ETA_STUDY", "C_STUDY", "fig8_summary", "seed_printed_stick_forces"]
