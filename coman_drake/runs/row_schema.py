"""One declared Parquet schema per runs folder, so that ``OUT/runs`` reads as one table with
``pandas.read_parquet(OUT / "runs")`` or ``pyarrow.dataset.dataset(OUT / "runs")``.

Every row file of a folder is written with the same schema: the swept values of its runs (their
types read from the runs before any executes), then every column a row can carry
(:data:`ROW_COLUMNS`, null where a row has no such value). A metric that is a list of lists is
JSON text; a value no column declares goes, as JSON, into ``extra_json`` (a run never fails on
it, and a test keeps the table complete).
"""

import json
import math

#: Every column a row may carry beyond its swept values, by type. The metrics are those of
#: ``runs.metrics.ComputeMetrics`` (and the walking metrics), the rest the sweep's and the
#: benches' own.
_STRING = ("run_id", "baseline", "name", "controller", "fall_reason", "fall_event",
           "divergence_reason", "settle_note", "cop_range_m_note", "ik_residual_note",
           "status", "error", "package_version", "drake_version", "sensing", "configuration",
           "protocol", "axis", "extra_json")
#: Lists of lists (or their placeholders): JSON text.
_JSON = ("cop_range_m", "landing_impact_range_N")
_BOOL = ("fell", "diverged", "settled")
_INT = ("seed", "nonfinite_command_ticks", "ik_held_ticks", "steps", "swings", "brief_unloads",
        "steps_planned")
_FLOAT = ("duration_s", "realtime_factor", "torso_tilt_max_deg", "com_outside_support_s",
          "settle_time_s", "settle_window_s", "estimate_error_rms_deg", "estimate_error_max_deg",
          "foot_inclination_error_max_deg", "foot_tilt_max_deg", "support_margin_min_m",
          "support_margin_min_with_support_m", "no_support_s", "ik_residual_max",
          "fall_time_s", "fall_time_after_event_s", "divergence_time_s",
          "swing_clearance_min_m", "swing_clearance_mean_m", "cop_at_sole_edge_fraction",
          "grf_z_oscillation_N", "grf_z_oscillation_sampled_N", "grf_z_gait_amplitude_N",
          "grf_z_oscillation_local_N", "grf_z_oscillation_plate_N", "wall_time_s",
          "amplitude_pp_deg")
_FLOAT_LIST = ("foot_inclination_error_max_xy_deg", "estimate_error_rms_xy_deg",
               "estimate_error_mean_xy_deg", "estimate_error_std_xy_deg",
               "platform_amplitude_deg", "cop_x_range_m", "cop_y_range_m",
               "grf_z_oscillation_per_cycle_N", "touchdown_lag_mean_ms", "touchdown_lag_std_ms",
               "first_contact_lag_mean_ms", "first_contact_lag_std_ms",
               "touchdown_rebound_fraction", "landing_lag_residual_ms",
               "landing_impact_residual_N", "torso_roll_range_deg", "torso_pitch_range_deg",
               "sway_true_deg", "sway_estimated_deg", "platform_deg")
_STRING_LIST = ("extensions",)


def _Types():
    import pyarrow as pa

    kinds = ((_STRING + _JSON, pa.string()), (_BOOL, pa.bool_()), (_INT, pa.int64()),
             (_FLOAT, pa.float64()), (_FLOAT_LIST, pa.list_(pa.float64())),
             (_STRING_LIST, pa.list_(pa.string())))
    return {name: kind for names, kind in kinds for name in names}


#: The declared columns: name → pyarrow type (built on first use: pyarrow loads lazily).
ROW_COLUMNS = None


def RowColumns() -> dict:
    """:data:`ROW_COLUMNS`, built on first use."""
    global ROW_COLUMNS
    if ROW_COLUMNS is None:
        ROW_COLUMNS = _Types()
    return ROW_COLUMNS


def _ValueType(field: str, values):
    """The pyarrow type of a swept field from its values over the runs (numbers → float64)."""
    import pyarrow as pa

    kinds = {type(v) for v in values if v is not None}
    if kinds <= {str}:
        return pa.string()
    if kinds <= {bool}:
        return pa.bool_()
    if kinds <= {int, float}:
        return pa.float64()
    if kinds <= {list}:
        return pa.list_(pa.float64())
    raise ValueError(f"swept field {field!r}: values of types {sorted(k.__name__ for k in kinds)}"
                     " (accepted: all numbers, all lists of numbers, all strings or all "
                     "booleans)")


def RowSchema(runs):
    """The one schema of every row file of ``runs`` (:class:`~coman_drake.runs.sweep.SweepRun`):
    their swept values' columns (in the first run's order), then :data:`ROW_COLUMNS`.
    """
    import pyarrow as pa

    fields, seen = [], set()
    for run in runs:
        for name in run.values:
            if name not in seen:
                seen.add(name)
                fields.append(name)
    columns = [pa.field(name, _ValueType(name, [r.values.get(name) for r in runs]))
               for name in fields]
    columns += [pa.field(name, kind) for name, kind in RowColumns().items() if name not in seen]
    return pa.schema(columns)


def _Cell(value, kind):
    import pyarrow as pa

    if value is None:
        return None
    if pa.types.is_string(kind) and not isinstance(value, str):
        return json.dumps(value)
    if pa.types.is_floating(kind) and isinstance(value, (int, float)) and not isinstance(
            value, bool):
        return float(value)
    if pa.types.is_list(kind) and pa.types.is_floating(kind.value_type):
        return [None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)
                for v in value]
    return value


def RowTable(row: dict, schema):
    """``row`` as a one-row pyarrow Table of ``schema``: every declared column (null where the
    row has none), undeclared values as JSON text in ``extra_json``.
    """
    import pyarrow as pa

    names = set(schema.names)
    extra = {k: v for k, v in row.items() if k not in names}
    cells = {f.name: [_Cell(row.get(f.name), f.type)] for f in schema}
    if extra:
        cells["extra_json"] = [json.dumps(extra, default=str)]
    return pa.Table.from_pydict(cells, schema=schema)


__all__ = ["ROW_COLUMNS", "RowColumns", "RowSchema", "RowTable"]
