"""Tables of numpy columns: what ``Scenario.coverage`` and ``sweep`` return."""

from __future__ import annotations

from typing import Any

import numpy as np


class Table(dict[str, np.ndarray]):
    """Columns of equal length, by name, in order: a ``dict`` of numpy arrays.

    ``pandas.DataFrame(table)`` accepts it as it is; ``to_pandas()`` does that for you. Missing
    values are NaN in float columns and -1 in integer columns (for example ``mcs`` where an AU has
    no link, ``hops`` where a sweep instance has no path).
    """

    @property
    def columns(self) -> list[str]:
        """The column names, in order."""
        return list(self.keys())

    @property
    def nrows(self) -> int:
        """The number of rows (``len(table)`` is the number of columns, as for any ``dict``)."""
        for column in self.values():
            return int(column.shape[0])
        return 0

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (needs pandas: ``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Table.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(dict(self))

    def __repr__(self) -> str:
        names = ", ".join(f"{k}: {v.dtype}" for k, v in self.items())
        return f"Table({self.nrows} rows; {names})"
