"""Controllers of the thesis (Ch. 4, App. D) behind one interface (``base.Controller``).

Modules: ``nlc`` (Near IO linearizing force, load-force, position and cascade controllers,
Eq 4.13-4.43), ``sliding_mode`` (Eq 4.51-4.57), ``linear`` (PID, PID+Delta p, LSFI, App. D),
``friction_estimate`` (Eq 4.47-4.48), ``references`` (sine, chirp, smooth steps Eq 4.70),
``measurement`` (ideal or filtered measurement chains), ``closed_loop`` (runs on the rig),
``native`` (a controller's law run inside the servo-actuator plugin), ``identification``
(grey-box least squares, App. B), ``relative_gain`` (time-domain RGA, Eq 5.10-5.13);
beyond the thesis, the outer loop of response replication: ``frf`` (MIMO H1 frequency
responses, multiple coherence, regularized inverses) and ``replication`` (the drive
iteration, an iterative learning controller around the inner loops).
"""

from roadsim.controllers.base import Controller, Measurement
from roadsim.controllers.linear import LSFI, PIDDeltaP, place_gains
from roadsim.controllers.nlc import (
    Cascade,
    NLCForce,
    NLCLoadForce,
    NLCPosition,
    RobustCascade,
    ValveAwareNLC,
    cascade_gains,
    lqr_position_gains,
    position_gains,
)
from roadsim.controllers.references import Chirp, Sine, SmoothSteps
from roadsim.controllers.sliding_mode import SlidingModeForce, gain_bound

__all__ = [
    "Cascade", "Chirp", "Controller", "LSFI", "Measurement", "NLCForce", "NLCLoadForce",
    "NLCPosition", "PIDDeltaP", "RobustCascade", "ValveAwareNLC", "Sine", "SlidingModeForce", "SmoothSteps", "cascade_gains",
    "gain_bound", "lqr_position_gains", "place_gains", "position_gains",
]
