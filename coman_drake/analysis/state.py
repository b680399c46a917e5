"""The discrete state of a diagram as one vector, and its names and axes.

Every stateful block of the package says its own state's names (``state_names()``); a
MultibodyPlant names its state with ``GetStateNames``. Nothing here hard-codes a block's layout.
"""


import numpy as np
from pydrake.multibody.plant import MultibodyPlant


def _Flatten(values) -> np.ndarray:
    """All groups of a DiscreteValues as one vector (float or AutoDiffXd)."""
    groups = [values.get_vector(i).CopyToVector() for i in range(values.num_groups())]
    return np.concatenate(groups) if groups else np.zeros(0)


def GetDiscreteState(context) -> np.ndarray:
    """The whole discrete state of a (diagram) context as one vector, groups in order."""
    return _Flatten(context.get_discrete_state())


def SetDiscreteState(context, x):
    """Sets the whole discrete state of a (diagram) context from one vector, groups in order."""
    values = context.get_discrete_state()
    start = 0
    for i in range(values.num_groups()):
        size = values.get_vector(i).size()
        context.SetDiscreteState(i, x[start:start + size])
        start += size
    if start != len(x):
        raise ValueError(f"discrete state has {start} entries, got {len(x)}")


def _DiscreteGroupSizes(system, context=None) -> list:
    """Sizes of the discrete state groups of a system (its default context, or ``context``)."""
    context = system.CreateDefaultContext() if context is None else context
    return [context.get_discrete_state(i).size() for i in range(context.num_discrete_state_groups())]


def _StatefulSystems(diagram) -> list:
    """(system, number of discrete state entries) in the order of the diagram context's groups.

    Checked against the diagram's own groups: a DiagramContext lists its subsystems' groups in
    subsystem order, which is the order of ``GetSystems()``.
    """
    systems, sizes = [], []
    for system in diagram.GetSystems():
        group_sizes = _DiscreteGroupSizes(system)
        if group_sizes:
            systems.append((system, sum(group_sizes)))
            sizes += group_sizes
    if sizes != _DiscreteGroupSizes(diagram):
        raise RuntimeError(f"{diagram.get_name()}: subsystem discrete groups {sizes} do not match "
                           f"the diagram's {_DiscreteGroupSizes(diagram)}")
    return systems


def StateLabels(diagram) -> list:
    """Names of the diagram's discrete state entries, ``"<system>/<entry>"``, in the context's order.

    Systems with a ``state_names()`` method (every stateful block of this package) name their
    entries; a MultibodyPlant its state (``GetStateNames``: ``<joint>_q``, ``<joint>_w``,
    ``<body>_qw`` ..., ``<body>_vx`` ...); others (Drake primitives) get ``"x<k>"``.
    """
    labels = []
    for system, size in _StatefulSystems(diagram):
        names = _KnownStateNames(system, size)
        if len(names) != size:
            raise RuntimeError(f"{system.get_name()}: {len(names)} state names for {size} entries")
        labels += [f"{system.get_name()}/{name}" for name in names]
    return labels


def _KnownStateNames(system, size) -> list:
    """State entry names of ``system`` (see ``StateLabels``): its own ``state_names()``, a
    MultibodyPlant's ``GetStateNames``, else ``x<k>`` (e.g. a Drake primitive).
    """
    if hasattr(system, "state_names"):
        return list(system.state_names())
    if isinstance(system, MultibodyPlant):
        names = list(system.GetStateNames(False))
        return names if len(set(names)) == len(names) else list(system.GetStateNames(True))
    return [f"x{k}" for k in range(size)]


def StateAxes(diagram, axes_by_system=None) -> list:
    """Per discrete state entry, the axis ``"x"``/``"y"`` it belongs to, or None.

    Entries named ``..._x``/``..._y`` (``ReducedPendulum``, ``AdmittanceController``) take that axis;
    ``DelayLine`` entries the axis of their component; other systems' entries the tuple given in
    ``axes_by_system[name]`` (one per entry), else None (e.g. the controller's ``initialised`` flag).
    """
    axes_by_system = axes_by_system or {}
    axes = []
    for system, size in _StatefulSystems(diagram):
        if system.get_name() in axes_by_system:
            entry_axes = tuple(axes_by_system[system.get_name()])
        elif hasattr(system, "state_axes"):
            entry_axes = system.state_axes()
        elif hasattr(system, "state_names"):
            entry_axes = tuple(name[-1] if name[-2:] in ("_x", "_y") else None
                               for name in system.state_names())
        else:
            entry_axes = (None,) * size
        if len(entry_axes) != size:
            raise RuntimeError(f"{system.get_name()}: {len(entry_axes)} axes for {size} entries")
        axes += list(entry_axes)
    return axes
