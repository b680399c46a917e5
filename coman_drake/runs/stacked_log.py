"""Many signals logged by one logger: a C++ ``Multiplexer`` stacks them into one
``VectorLogSink``, so a run has one logging event per period instead of one per signal.
"""

from pydrake.systems.primitives import LogVectorOutput, Multiplexer


class StackedLog:
    """The signals ``ports`` (name → output port) logged every ``period_s`` (s) by one logger.

    Build it before ``builder.Build()``; after the run, :meth:`Read` gives each signal as an
    (N, size) array and ``"t"`` the N sample times (s).
    """

    def __init__(self, builder, ports: dict, period_s: float, name: str = "logged_signals"):
        ports = dict(ports)
        if not ports:
            raise ValueError("StackedLog: no signals to log")
        mux = builder.AddNamedSystem(name, Multiplexer([p.size() for p in ports.values()]))
        self._columns, start = {}, 0
        for i, (signal, port) in enumerate(ports.items()):
            builder.Connect(port, mux.get_input_port(i))
            self._columns[signal] = (start, start + port.size())
            start += port.size()
        self.logger = LogVectorOutput(mux.get_output_port(), builder, period_s)

    def Read(self, root_context) -> dict:
        """Signal name → (N, size) array of its samples, and ``"t"`` → (N,) times (s)."""
        log = self.logger.FindLog(root_context)
        data = log.data()
        out = {name: data[a:b].T.copy() for name, (a, b) in self._columns.items()}
        out["t"] = log.sample_times().copy()
        return out


__all__ = ["StackedLog"]
