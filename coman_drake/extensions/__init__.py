"""Our extensions of the paper's controller: each a named part, off in the paper's controller.

Each module holds one concept, its settings and the hooks where it acts
(:class:`~coman_drake.extensions.base.Extension`); the paper's blocks never import this package
— a block is *given* a strategy, and a signal path is a LeafSystem of its own. A scenario names
the extensions on in ``controller.extensions`` (a list of names, or a preset's name); the
settings of each are ``controller.<name>``.

The registry :data:`EXTENSIONS` lists them in the order the paper's stabiliser applies them;
:data:`PRESETS` names the sets the shipped scenarios use:

- ``standing`` — the sag compensation and the IMU latency compensation (Experiments I–IV, the
  standing sweeps);
- ``walking`` — those and every walking extension (Experiment V's three scenarios and the
  walking families).
"""

from coman_drake.extensions.base import Extension
from coman_drake.extensions.com_filter import ComFilterExtension, ComFilterParams, MatchedEquilibrium
from coman_drake.extensions.fresh_feet import FreshFeetExtension, FreshFeetOnly
from coman_drake.extensions.imu_latency import (
    ImuLatencyCompensation,
    ImuLatencyExtension,
    ImuLatencyParams,
)
from coman_drake.extensions.roll_probe import (
    DoubleSupportRollProbe,
    EdgePitchExtension,
    RollProbeExtension,
)
from coman_drake.extensions.sag_compensation import (
    SagCompensationExtension,
    SagCompensationParams,
    SagCompensator,
)
from coman_drake.extensions.stance_anchor import StanceAnchor, StanceAnchorExtension, StanceAnchorParams
from coman_drake.extensions.stopping_step import SettleStep, StoppingStepExtension
from coman_drake.extensions.support_authority import (
    SupportAuthority,
    SupportAuthorityExtension,
    SupportAuthorityParams,
)
from coman_drake.extensions.swing_levelling import SwingLevellingExtension, SwingSoleLevelling
from coman_drake.extensions.torso_feedback import (
    TorsoFeedbackExtension,
    TorsoFeedbackParams,
    TorsoImuFeedback,
)
from coman_drake.extensions.tracking_filter import TrackingFilter, TrackingFilterExtension

#: Every extension by name, in the order the paper's stabiliser applies them (a measurement
#: anchored before it is filtered, the torso command turned before the swing sole levels to it).
EXTENSIONS = {cls.NAME: cls for cls in (
    ImuLatencyExtension, StoppingStepExtension, FreshFeetExtension, RollProbeExtension,
    EdgePitchExtension, TrackingFilterExtension, StanceAnchorExtension, ComFilterExtension,
    SupportAuthorityExtension, TorsoFeedbackExtension, SwingLevellingExtension,
    SagCompensationExtension)}

#: The sets the shipped scenarios use, by name.
PRESETS = {
    "standing": ("sag_compensation", "imu_latency_compensation"),
    "walking": tuple(EXTENSIONS),
}


def ExpandExtensions(names, prefix: str = "controller.extensions") -> tuple:
    """The extension names of ``names`` (names and preset names), presets expanded, each once,
    in the registry's order.

    Raises:
        ValueError: an unknown name, or an extension without one it requires; the message names
            ``prefix`` and the accepted names.
    """
    if isinstance(names, str):
        names = [names]
    chosen = set()
    for i, name in enumerate(names):
        if name in PRESETS:
            chosen.update(PRESETS[name])
        elif name in EXTENSIONS:
            chosen.add(name)
        else:
            raise ValueError(f"{prefix}[{i}] = {name!r}: accepted an extension "
                             f"{sorted(EXTENSIONS)} or a preset {sorted(PRESETS)}")
    for name in chosen:
        missing = [r for r in EXTENSIONS[name].REQUIRES if r not in chosen]
        if missing:
            raise ValueError(f"{prefix}: {name!r} needs {missing} beside it")
    return tuple(name for name in EXTENSIONS if name in chosen)


__all__ = ["ComFilterExtension", "ComFilterParams", "DoubleSupportRollProbe",
           "EXTENSIONS", "EdgePitchExtension", "ExpandExtensions", "Extension",
           "FreshFeetExtension", "FreshFeetOnly", "ImuLatencyCompensation", "ImuLatencyExtension",
           "ImuLatencyParams", "MatchedEquilibrium", "PRESETS", "RollProbeExtension",
           "SagCompensationExtension", "SagCompensationParams", "SagCompensator", "SettleStep",
           "StanceAnchor", "StanceAnchorExtension", "StanceAnchorParams",
           "StoppingStepExtension", "SupportAuthority", "SupportAuthorityExtension",
           "SupportAuthorityParams", "SwingLevellingExtension", "SwingSoleLevelling",
           "TorsoFeedbackExtension", "TorsoFeedbackParams", "TorsoImuFeedback", "TrackingFilter",
           "TrackingFilterExtension"]
