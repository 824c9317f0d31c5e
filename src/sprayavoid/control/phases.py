"""The guidance's flight phases and the outer loop's command modes (plain constants, no compiled
code: read by the mission's sprayer rule and the logs as well as by the guidance)."""

PH_TAKEOFF, PH_ALIGN, PH_TRACK, PH_DONE = 0, 1, 2, 3
PHASE_NAMES = ("takeoff", "align", "track", "done")
MODE_GUIDE, MODE_VELOCITY = 0, 1
#: guidance events of one step: nothing, a new leg started its alignment, the mission is complete
EV_NONE, EV_NEW_LEG, EV_DONE = 0, 1, 2
