"""Reading back a recorded run: an LCM log (``lcm-logger``, or ``hybridsim run --lcm-url
file://LOG``) read by the library's reader, the same code as ``hybridsim analyze LOG``."""

import os

from . import _hybridsim
from ._results import Record, Result

__all__ = ["read_log", "analyze", "Log", "Analysis"]


def _record(v):
    return Record(v) if isinstance(v, dict) else v


class Log(Result):
    """The frames and facts of an LCM log, as :func:`read_log` returns them; mapping
    access (``log["bytes"]``) and ``to_dict()`` (a deep copy) give the whole document.

    Attributes
    ----------
    frames : dict of str to numpy.ndarray
        One array per column of ``hybridsim analyze LOG --csv``, in its order and with its
        values: ``frame``, ``seq``, ``wall_time_ns`` int64, ``overrun`` bool, the others
        float64. The frames are ordered by sequence number, duplicates removed.
    columns : list of str
        The CSV header's names in order: the keys of ``frames``, but that a name the
        header repeats is a key with ``.1``, ``.2``, ... added (as pandas reads the CSV).
    problems : list of dict
        What is wrong in the file and where, ``{"offset", "event", "what"}``; empty for a
        whole log. The damaged parts are skipped and the rest is read.
    complete : bool
        The recording is whole: its last run message is the run's end and no frame is
        missing by sequence number. (``problems`` may still list e.g. bytes after the end;
        ``hybridsim analyze`` exits 0 when ``complete and not problems``.)
    run : Record or None
        The loop's configuration (the run message's ``config_json``): the first run
        message's; None without one.
    first_run, last_run : Record or None
        The first and the last run message (``hybridsim.run_t``), every field as sent.
    summary : Record or None
        The last run message's ``summary_json``: the live run's ``--json`` document (None
        before its end).
    clock : str or None
        ``"virtual"`` or ``"realtime"`` (the last run message's); None without one.
    path, channel : str
        The file read and the channel prefix.
    bytes, events, frame_messages, other_events, run_messages, frame_count : int
        The file's size, the whole events in it, the frame messages among them, the
        events on other channels, the run messages sent (by their sequence number), the
        frames read. These and the next are :func:`analyze`'s ``log`` section (whose
        ``frames`` is ``frame_count`` here).
    first_frame, last_frame : int or None
        The first and last frame index read.
    missing, duplicates : int
        Frames missing by sequence number, and frames read twice (left out).
    gaps : list of dict
        Where frames are missing: ``{"after_seq", "missing", "frame_before", "frame_after"}``.
    end_message, mixed_shapes : bool
        The last run message is the run's end; frames of another shape were left out.
    """

    __slots__ = ()

    @property
    def frames(self):
        return self._d["frames"]

    @property
    def columns(self):
        return self._d["columns"]

    @property
    def problems(self):
        return self._d["problems"]

    @property
    def complete(self):
        return bool(self._d["end_message"]) and self._d["missing"] == 0

    @property
    def run(self):
        return _record(self._d["config"])

    def to_pandas(self):
        """The frames as a pandas DataFrame, one column per ``frames`` key, in order.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            pandas is not installed.
        """
        try:
            import pandas
        except ImportError as e:
            raise ImportError("Log.to_pandas needs pandas (Debian python3-pandas, or pip install pandas); "
                              "Log.frames is the same data as a dict of numpy arrays") from e
        return pandas.DataFrame(self.frames, copy=False)

    # The document holds numpy arrays, which dict equality cannot compare.
    __eq__ = object.__eq__
    __hash__ = None

    def __repr__(self):
        return (f"Log({self._d['path']!r}: {self._d['frame_count']} frames, {self._d['missing']} missing, "
                f"{len(self._d['problems'])} problems{', complete' if self.complete else ''})")


class Analysis(Result):
    """The analysis of an LCM log, as :func:`analyze` returns it: ``to_dict()`` and
    mapping access are the document ``hybridsim analyze LOG --json`` writes; its sections
    are attributes too (a Record, or None where the document has null or lacks one).

    Attributes
    ----------
    log : Record
        What was read: ``bytes``, ``events``, ``frames``, ``missing``, ``gaps``,
        ``duplicates``, ``problems``, ...
    config, run : Record or None
        The loop's configuration, and the last run message's ``status``, ``clock``,
        ``frame_s``, ``frames_total``, ``frames_done``, ``completed``, ...
    measured, measured_segment : Record or None
        The run measured again from the logged frames, and which frames were measured;
        None when it could not be (no run message, no frames, no ADC channel).
    measured_note : str or None
        Why ``measured`` is None.
    theory, live_measured, live_timing, lcm : Record or None
        The live run's own figures, from its end message.
    agreement : Record or None
        ``|measured - live_measured|`` of ``zeta_hat`` and ``freq_ratio``, when both exist.
    timing : Record or None
        The real-time timing of the logged frames (None for a virtual run).
    complete : bool
        The log holds the run's end message and no frame is missing by sequence number.
    """

    __slots__ = ()

    def _section(self, name):
        return _record(self._d.get(name))

    log = property(lambda self: self._section("log"))
    config = property(lambda self: self._section("config"))
    run = property(lambda self: self._section("run"))
    measured = property(lambda self: self._section("measured"))
    measured_segment = property(lambda self: self._section("measured_segment"))
    measured_note = property(lambda self: self._d.get("measured_note"))
    theory = property(lambda self: self._section("theory"))
    live_measured = property(lambda self: self._section("live_measured"))
    live_timing = property(lambda self: self._section("live_timing"))
    lcm = property(lambda self: self._section("lcm"))
    agreement = property(lambda self: self._section("agreement"))
    timing = property(lambda self: self._section("timing"))

    @property
    def complete(self):
        log = self._d["log"]
        return bool(log["end_message"]) and log["missing"] == 0


def _path(path):
    return os.fsdecode(os.fspath(path))  # TypeError for anything but str, bytes, os.PathLike


def read_log(path, channel="HYBRIDSIM"):
    """Reads the frames and facts of a run recorded in an LCM log.

    The library's reader, the one ``hybridsim analyze`` uses: every event is scanned,
    damaged or cut-off parts are reported in ``problems`` and skipped, the frames
    (``frame_t`` on ``CHANNEL_FRAME`` or ``frame_batch_t`` on ``CHANNEL_FRAMES``) are
    ordered by sequence number with duplicates removed and gaps counted.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The log file (``lcm-logger -f LOG``, or ``hybridsim run --lcm-url file://LOG``).
    channel : str, optional
        The run's channel prefix (``--lcm-channel``), default ``"HYBRIDSIM"``.

    Returns
    -------
    Log
        ``frames``: a dict of numpy arrays keyed by the columns of ``hybridsim analyze LOG
        --csv``, with its values; ``problems``, ``complete``, ``run`` and the log's facts.
        A damaged log is no error: its problems are listed and what is whole is read.

    Raises
    ------
    InputError
        (a ValueError) The file cannot be read, is not an LCM log, or holds no hybridsim
        message on ``CHANNEL_*``: the message of ``hybridsim analyze``.
    TypeError
        ``path`` is not a str, bytes or os.PathLike, or ``channel`` not a str.
    """
    return Log(_hybridsim._read_log(_path(path), channel))


def analyze(path, channel="HYBRIDSIM"):
    """Measures a run recorded in an LCM log again, as ``hybridsim analyze LOG --json``.

    The logged frames are measured the way the live run measured itself (channel 0's raw
    value, every ``publish_every`` frames, against the run's ``a`` and ``zeta``); with gaps,
    the longest stretch without one. The live run's own figures (from its end message)
    are beside them.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The log file.
    channel : str, optional
        The run's channel prefix (``--lcm-channel``), default ``"HYBRIDSIM"``.

    Returns
    -------
    Analysis
        The ``--json`` document: ``to_dict()`` is equal to what ``hybridsim analyze LOG
        --json`` writes; ``measured``, ``theory``, ``agreement``, ``timing``, ``log``, ...
        as attributes.

    Raises
    ------
    InputError
        (a ValueError) The file cannot be read, is not an LCM log, or holds no hybridsim
        message on ``CHANNEL_*``: the message of ``hybridsim analyze``.
    TypeError
        ``path`` is not a str, bytes or os.PathLike, or ``channel`` not a str.
    """
    return Analysis(_hybridsim._analyze(_path(path), channel))
