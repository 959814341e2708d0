"""The result types: objects with attributes, over the document the command line writes with
``--json`` (``to_dict()``), which also stays reachable by mapping access (``r["measured"]``)
so that scripts written against the dict results go on working."""

import copy

__all__ = ["Result", "Record"]


class Record:
    """A JSON object as attributes: ``rec.zeta_hat`` is ``rec["zeta_hat"]``; nested objects
    are Records too. ``to_dict()`` gives the plain dict."""

    __slots__ = ("_d",)

    def __init__(self, d):
        object.__setattr__(self, "_d", d if d is not None else {})

    def __getattr__(self, name):
        try:
            v = self._d[name]
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no field {name!r} "
                                 f"(fields: {', '.join(self._d)})") from None
        return Record(v) if isinstance(v, dict) else v

    def __setattr__(self, name, value):
        raise AttributeError("results are read-only")

    def __getitem__(self, key):
        return self._d[key]

    def __contains__(self, key):
        return key in self._d

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)

    def keys(self):
        return self._d.keys()

    def items(self):
        return self._d.items()

    def values(self):
        return self._d.values()

    def get(self, key, default=None):
        return self._d.get(key, default)

    def __reduce__(self):
        # Sent between processes (a dask worker's result): every slot of the class and its
        # bases, restored without __setattr__ (read-only).
        state = {}
        for cls in type(self).__mro__:
            for name in getattr(cls, "__slots__", ()):
                state[name] = object.__getattribute__(self, name)
        return _restore, (type(self), state)

    def to_dict(self):
        """A deep copy of the document as plain dicts and lists."""
        return copy.deepcopy(self._d)

    def __eq__(self, other):
        if isinstance(other, Record):
            return self._d == other._d
        if isinstance(other, dict):
            return self._d == other
        return NotImplemented

    def __repr__(self):
        keys = ", ".join(list(self._d)[:8])
        return f"{type(self).__name__}({keys}{', ...' if len(self._d) > 8 else ''})"


def _restore(cls, state):
    obj = object.__new__(cls)
    for name, value in state.items():
        object.__setattr__(obj, name, value)
    return obj


class Result(Record):
    """Base of the results of hybridsim's functions: the command's ``--json`` document as
    ``to_dict()`` and mapping access, with typed attributes added by each subclass."""

    __slots__ = ()
