"""Rule sets: named switches over the kernel's behaviour (`SWITCHES`), the `thesis`
and `scout-2018` profiles, and `Rules`, the typed rule set every run carries."""

from scoutsim.rules.rules import (
    PROFILE_DESCRIPTIONS,
    SCOUT_2018,
    THESIS,
    THESIS_RULES,
    Rules,
    profiles,
)
from scoutsim.rules.switches import GROUPS, SWITCHES, Switch

__all__ = [
    "GROUPS",
    "PROFILE_DESCRIPTIONS",
    "SCOUT_2018",
    "SWITCHES",
    "THESIS",
    "THESIS_RULES",
    "Rules",
    "Switch",
    "profiles",
]
