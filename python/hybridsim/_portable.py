"""A Loop made again in another process or on another machine (a dask worker, which may not
have the loop's files): pickling a Loop sends what it was read from (the loop file's text and
the bytes of every table it names, or the built-in loop's arguments), and the receiving side
hands the same text to the same library reader, with the tables in a private temporary
directory, so that both sides hold the same LoopSpec and compute the same figures."""

import json
import os
import re
import shutil
import tempfile

from . import _hybridsim

__all__ = ["payload", "rebuild"]


def _read(path):
    with open(path, "rb") as f:
        return f.read()


def payload(loop):
    """What rebuild() needs to make `loop` again: plain data (strings, bytes, dicts)."""
    src = loop._source
    if src is None:
        raise TypeError("this Loop cannot be sent to another process (it was not made by Loop.builtin, "
                        "Loop.from_file, Loop.from_dict or Loop.held)")
    kind = src[0]
    if kind == "payload":  # made by rebuild(): sent on as it came
        return src[1]
    if kind == "builtin":
        args = dict(src[1])
        table = args.pop("table")
        out = {"kind": "builtin", "args": args, "origin": loop._loop.origin}
        if table is not None:
            path = os.fspath(table)
            out["table"] = (os.path.basename(path), _read(path))
        return out
    if kind == "held":
        return {"kind": "held", "parent": payload(src[1]), "values": src[2], "origin": loop._loop.origin}
    if kind == "file":
        path = src[1]
        text = _read(path).decode("utf-8")
        origin, base, inputs = path, os.path.dirname(path), src[2]
    else:  # "text": a dict's document
        text, origin, base, inputs = src[1], src[2], src[3], src[4]
    tables = [(where, _read(p)) for where, p in _hybridsim._loop_file_tables(text, base)]
    return {"kind": "text", "text": text, "origin": origin, "tables": tables, "inputs": inputs,
            "repr_origin": loop._loop.origin, "source_kind": kind}


_WHERE = re.compile(r"functions\[(\d+)\]\.table")


# Loops made by rebuild() in this process (a worker's count shows each loop arrived once).
REBUILDS = 0


def rebuild(p):
    """The Loop that payload() described."""
    global REBUILDS
    REBUILDS += 1
    return _make(p)


def _make(p):
    from . import Loop

    kind = p["kind"]
    if kind == "held":
        return _make(p["parent"]).held(p["values"])
    with tempfile.TemporaryDirectory(prefix="hybridsim-loop-") as d:
        # The tables are read when the loop is made: the directory is not needed afterwards.
        if kind == "builtin":
            args = dict(p["args"])
            if "table" in p:
                name, data = p["table"]
                path = os.path.join(d, name)
                with open(path, "wb") as f:
                    f.write(data)
                args["table"] = path
            loop = Loop.builtin(**args)
            loop._loop.origin = p["origin"]
            loop._source = ("payload", p)
            return loop
        doc = json.loads(p["text"])
        for k, (where, data) in enumerate(p["tables"]):
            i = int(_WHERE.fullmatch(where).group(1))
            name = doc["functions"][i]["table"]
            local = f"table{k}_{os.path.basename(name)}"
            with open(os.path.join(d, local), "wb") as f:
                f.write(data)
            doc["functions"][i]["table"] = local
        text = json.dumps(doc)
        inputs = p["inputs"]
        lp = _hybridsim._Loop.from_text(text, p["origin"], d, inputs.get("input"), inputs.get("amplitude"),
                                        inputs.get("input_freq"))
        lp.origin = p["repr_origin"]
        return Loop(lp, ("payload", p))
