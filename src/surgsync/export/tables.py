"""The parquet files of a LeRobot v3.0 dataset, written with pyarrow alone (no pandas, no datasets).

Column types are the ones LeRobot's own writer (Hugging Face ``datasets``) produces, so its loader
casts nothing: vectors as fixed-size lists, ``timestamp`` float32, indices int64; per-episode
statistics as (nested) lists of float64 (int64 for the extremes of integer features).
"""
from __future__ import annotations

import json
import pathlib
from typing import Dict, List, Mapping, Sequence

import numpy as np

from ..clip.errors import ClipError


def import_pyarrow():
    """pyarrow and pyarrow.parquet; a one-line ClipError naming the set-up where it is missing."""
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError as err:
        raise ClipError("pyarrow is not installed for this python: run `make deps` (it makes the venv "
                        "build/venv) and use build/venv/bin/python3") from err
    return pyarrow


ARROW_TYPES = {"float32": "float32", "float64": "float64", "int64": "int64", "bool": "bool_"}


def feature_type(feature: Mapping):
    """Arrow type of a non-video feature: a scalar for shape (1,), else a fixed-size list."""
    pa = import_pyarrow()
    scalar = getattr(pa, ARROW_TYPES[feature["dtype"]])()
    shape = tuple(feature["shape"])
    return scalar if shape == (1,) else pa.list_(scalar, int(np.prod(shape)))


def frames_table(columns: Mapping[str, np.ndarray], features: Mapping[str, Mapping]):
    """One episode's frames as an arrow table, columns in ``features`` order (videos excluded)."""
    pa = import_pyarrow()
    arrays, names = [], []
    for key, feature in features.items():
        if feature["dtype"] == "video":
            continue
        kind = feature_type(feature)
        values = np.asarray(columns[key], dtype=feature["dtype"])
        if pa.types.is_fixed_size_list(kind):
            flat = pa.array(values.reshape(-1), type=kind.value_type)
            arrays.append(pa.FixedSizeListArray.from_arrays(flat, kind.list_size))
        else:
            arrays.append(pa.array(values.reshape(-1), type=kind))
        names.append(key)
    return pa.Table.from_arrays(arrays, names=names)


def write_tables(tables: Sequence, path: pathlib.Path) -> None:
    pa = import_pyarrow()
    path.parent.mkdir(parents=True, exist_ok=True)
    pa.parquet.write_table(pa.concat_tables(tables), str(path))


def _nested_type(value: np.ndarray, scalar):
    pa = import_pyarrow()
    kind = scalar
    for _ in range(np.ndim(value)):
        kind = pa.list_(kind)
    return kind


def episodes_table(rows: Sequence[Dict[str, object]]):
    """meta/episodes/...parquet: one row per episode; numpy values become (nested) lists."""
    pa = import_pyarrow()
    columns = {}
    for key in rows[0]:
        values = [row[key] for row in rows]
        first = values[0]
        if isinstance(first, np.ndarray):
            scalar = pa.int64() if np.issubdtype(first.dtype, np.integer) else pa.float64()
            columns[key] = pa.array([v.tolist() for v in values], type=_nested_type(first, scalar))
        elif isinstance(first, list):
            columns[key] = pa.array(values, type=pa.list_(pa.string()))
        elif isinstance(first, float):
            columns[key] = pa.array(values, type=pa.float64())
        elif isinstance(first, str):
            columns[key] = pa.array(values, type=pa.string())
        else:
            columns[key] = pa.array(values, type=pa.int64())
    return pa.table(columns)


def write_tasks(tasks: List[str], path: pathlib.Path) -> None:
    """meta/tasks.parquet: column task_index, indexed by the task string.

    LeRobot reads this file with pandas and looks tasks up in the frame's index, so the file carries
    the pandas metadata that makes ``task`` the index (pandas itself is not needed to write it).
    """
    pa = import_pyarrow()
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [{"name": None, "field_name": None, "pandas_type": "unicode", "numpy_type": "object",
                            "metadata": {"encoding": "UTF-8"}}],
        "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
                     "numpy_type": "int64", "metadata": None},
                    {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object",
                     "metadata": None}],
        "attributes": {}, "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "1.5.3"}
    table = pa.table({"task_index": pa.array(range(len(tasks)), type=pa.int64()),
                      "task": pa.array(tasks, type=pa.string())})
    table = table.replace_schema_metadata({"pandas": json.dumps(pandas_meta)})
    path.parent.mkdir(parents=True, exist_ok=True)
    pa.parquet.write_table(table, str(path))


def table_nbytes(table) -> int:
    return int(table.nbytes)
