"""``Table``: a dict of equal-length columns (numpy arrays, or lists of str) with ``to_pandas()``."""


class Table(dict):
    """Columns of a table by name, in file order: ``t["v0_cm_s"]`` is a numpy array.

    ``to_pandas()`` gives a ``pandas.DataFrame`` when pandas is installed (it is not required).
    """

    @property
    def rows(self):
        """Number of rows (0 for a table without columns)."""
        for column in self.values():
            return len(column)
        return 0

    def to_pandas(self):
        """The table as a ``pandas.DataFrame`` (ImportError naming pandas when it is missing)."""
        try:
            import pandas
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError(
                "Table.to_pandas() needs pandas: pip install pandas"
            ) from e
        return pandas.DataFrame(dict(self))

    def __repr__(self):
        return f"Table({self.rows} rows: {', '.join(self.keys())})"
