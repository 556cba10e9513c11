"""Raw EMG from CSV or text files: Myo style (integer channels, no header) or headed, with or without time.

What the reader accepts:

- one sample a line, fields separated by commas, semicolons (then ``1,5`` is a decimal comma),
  tabs or runs of spaces, sniffed from the file; blank lines and ``#`` comments are ignored;
- an optional header row (names instead of numbers);
- an optional time column: named ``t``, ``time``, ``timestamp``, ... (a unit in the name such
  as ``time_ms`` or ``time [s]`` is honoured), or, without a header, a first column that
  increases all along. Without a unit its magnitude decides: seconds, ms, us or ns, whichever
  gives a plausible EMG rate (20 Hz to 20 kHz). Irregular timestamps are resampled onto a
  uniform clock; repeated ones (samples delivered in batches, as Bluetooth armbands do)
  only fix the overall rate;
- label columns are not channels: columns named ``label``, ``gesture``, ``class``, ... and,
  unless ``channels`` is given, trailing columns that look like labels (integers, few
  distinct values, long constant runs: the Myo dataset's gesture column);
- sample index columns (``index``, ``sample``, ...) are dropped.

Malformed lines (wrong field count, empty or non-numeric fields) are skipped and counted in
a warning; without a time column their samples are filled by interpolation so that every
line still stands for one sample period. A file is refused (:class:`DemoFormatError`) when
it is empty, when most lines are malformed, or when the values are NaN-ridden.
"""

from __future__ import annotations

import math
import re
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from chain_of_modality.errors import DemoFormatError
from chain_of_modality.media.files import file_label, require_file

DEFAULT_RATE = 200.0
"""Sample rate [Hz] assumed when a file has no time column and none is given (Myo armband)."""

RateOrigin = Literal["time-column", "given", "default"]

_FIX = "export one sample a line: numbers separated by commas, optionally a header and a time column"
_DELIMITERS = (",", ";", "\t", None)  # None: any run of whitespace
_SNIFF_LINES = 200
_MAX_MALFORMED_FRACTION = 0.5  # more malformed lines than this and the file is unusable
_MAX_NONFINITE_FRACTION = 0.1  # NaN-ridden: more non-finite values than this
_RATE_AGREEMENT = 0.05  # a given rate and a time column may differ by this fraction
_UNIFORM_TOLERANCE = 0.5  # timestamps this many sample periods off the uniform clock get resampled
_PLAUSIBLE_RATES = (20.0, 20_000.0)  # [Hz], one decade per candidate unit apart
_TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
_UNIT_TOKENS = {
    "s": "s",
    "sec": "s",
    "secs": "s",
    "seconds": "s",
    "ms": "ms",
    "msec": "ms",
    "millis": "ms",
    "milliseconds": "ms",
    "us": "us",
    "µs": "us",
    "usec": "us",
    "micros": "us",
    "microseconds": "us",
    "ns": "ns",
    "nanos": "ns",
}
_TIME_TOKENS = {"t", "time", "times", "timestamp", "timestamps", "ts", "elapsed"}
_INDEX_TOKENS = {"index", "idx", "sample", "samples", "counter", "count", "seq", "n", "i"}
_LABEL_TOKENS = {"label", "labels", "class", "gesture", "target", "marker", "event", "trigger", "annotation"}
_LABEL_MAX_DISTINCT = 16
_LABEL_MIN_MEAN_RUN = 20  # samples a label value lasts on average, at least


@dataclass(frozen=True)
class EmgRecording:
    """Raw EMG on a uniform sample clock.

    Attributes:
        samples: (n_samples, n_channels) float64, raw sensor units; sample i is at
            ``i / rate`` seconds from the start of the recording.
        rate: sample rate [Hz].
        channel_names: one name per channel (the header's, else ``ch1``, ``ch2``, ...).
        source: the file it came from, for messages.
        skipped_lines: malformed lines left out of (or interpolated over in) ``samples``.
        rate_origin: where ``rate`` comes from: the file's time column, the caller, or
            :data:`DEFAULT_RATE`.
    """

    samples: np.ndarray
    rate: float
    channel_names: tuple[str, ...]
    source: str = ""
    skipped_lines: int = 0
    rate_origin: RateOrigin = "given"

    def __post_init__(self) -> None:
        samples = np.asarray(self.samples, dtype=np.float64)
        if samples.ndim != 2 or samples.shape[0] == 0 or samples.shape[1] == 0:
            raise ValueError(
                f"EmgRecording: samples must be (n_samples, n_channels), got shape {samples.shape}"
            )
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"EmgRecording: rate must be a positive number of Hz, got {self.rate}")
        names = tuple(self.channel_names)
        if len(names) != samples.shape[1]:
            raise ValueError(f"EmgRecording: {len(names)} channel names for {samples.shape[1]} channels")
        object.__setattr__(self, "samples", samples)
        object.__setattr__(self, "channel_names", names)

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return self.samples.shape[0]

    @property
    def n_channels(self) -> int:
        """Number of channels."""
        return self.samples.shape[1]

    @property
    def duration(self) -> float:
        """Length [s]: ``n_samples / rate``."""
        return self.n_samples / self.rate


def read_emg_csv(path: str | Path, *, channels: int | None = None, rate: float | None = None) -> EmgRecording:
    """Read raw EMG from a CSV or whitespace-separated text file.

    Args:
        path: the file (see the module docstring for what it may hold).
        channels: take this many leading signal columns; later columns (labels, extras) are
            ignored. None: every signal column except trailing label-like ones.
        rate: sample rate [Hz] when the file has no time column. With a time column the
            column wins and a disagreeing ``rate`` is warned about.

    Returns:
        The recording on a uniform clock.

    Raises:
        ValueError: ``channels`` or ``rate`` is not positive.
        DemoFormatError: the file is missing or empty, most lines are malformed, too few
            signal columns for ``channels``, a broken time column, or NaN-ridden values.
    """
    if channels is not None and channels < 1:
        raise ValueError(f"read_emg_csv: channels must be at least 1, got {channels}")
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"read_emg_csv: rate must be a positive number of Hz, got {rate}")
    path = Path(path)
    label = file_label(path)
    require_file(path, _FIX)
    table = _parse_table(path.read_text(encoding="utf-8-sig", errors="replace"), label)
    time_column, index_columns = _time_and_index_columns(table, rate, label)
    named_labels = {
        c for c, name in enumerate(table.names) if table.has_header and _name_tokens(name) & _LABEL_TOKENS
    }
    signal = [c for c in range(table.width) if c != time_column and c not in index_columns | named_labels]
    signal = _choose_channels(table, signal, channels, label)
    names = tuple(table.names[c] if table.has_header else f"ch{i + 1}" for i, c in enumerate(signal))

    if time_column is None:
        # Every line is one sample period: keep malformed lines as gaps to interpolate over.
        values = table.values_with_gaps()[:, signal]
        rec_rate, origin = (rate, "given") if rate is not None else (DEFAULT_RATE, "default")
        if rate is None:
            warnings.warn(
                f"{label}: no time column and no rate given; assuming {DEFAULT_RATE:g} Hz (Myo armband)",
                stacklevel=2,
            )
    else:
        values, rec_rate = _on_uniform_clock(table, time_column, signal, label)
        origin = "time-column"
        if rate is not None and abs(rec_rate - rate) > _RATE_AGREEMENT * rate:
            warnings.warn(
                f"{label}: the time column gives {rec_rate:.1f} Hz, not the {rate:g} Hz given; "
                "using the time column",
                stacklevel=2,
            )
    if table.n_malformed:
        what = "interpolated over" if time_column is None else "left out"
        warnings.warn(
            f"{label}: skipped {table.n_malformed} malformed of {table.n_lines} lines "
            f"(first: {table.first_problem}); their samples are {what}",
            stacklevel=2,
        )
    values = _fill_nonfinite(values, names, table.n_malformed if time_column is None else 0, label)
    return EmgRecording(
        samples=values,
        rate=float(rec_rate),
        channel_names=names,
        source=str(path),
        skipped_lines=table.n_malformed,
        rate_origin=origin,
    )


def write_emg_csv(recording: EmgRecording, path: str | Path) -> None:
    """Write a recording as CSV: header ``t,<channel names>``, time in seconds, one sample a line.

    The time column makes the file self-describing: :func:`read_emg_csv` gets the rate back
    from it without being told.
    """
    times = np.arange(recording.n_samples) / recording.rate
    table = np.column_stack([times, recording.samples])
    header = ",".join(("t", *recording.channel_names))
    formats = ["%.9f"] + ["%.9g"] * recording.n_channels  # ns timestamps keep the rate to 1e-9
    np.savetxt(path, table, fmt=formats, delimiter=",", header=header, comments="")


# --- parsing --------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Table:
    """The numeric lines of a file.

    Attributes:
        names: one name per column (header names, else ``column 1``, ...).
        has_header: whether the first line was a header.
        rows: (n_good, width) float64, the well-formed lines.
        good: (n_lines,) bool, which data lines are well formed.
        line_numbers: (n_good,) 1-based line numbers of ``rows`` in the file.
        first_problem: where and why the first malformed line failed, or "".
    """

    names: tuple[str, ...]
    has_header: bool
    rows: np.ndarray
    good: np.ndarray
    line_numbers: np.ndarray
    first_problem: str

    @property
    def width(self) -> int:
        return len(self.names)

    @property
    def n_lines(self) -> int:
        return len(self.good)

    @property
    def n_malformed(self) -> int:
        return int(np.count_nonzero(~self.good))

    def values_with_gaps(self) -> np.ndarray:
        """(n_lines, width): every data line, NaN rows where a line was malformed."""
        values = np.full((self.n_lines, self.width), np.nan)
        values[self.good] = self.rows
        return values


def _parse_table(text: str, label: str) -> _Table:
    """Split, sniff and convert the data lines of a file."""
    lines = [
        (number, stripped)
        for number, raw in enumerate(text.splitlines(), 1)
        if (stripped := raw.strip()) and not stripped.startswith("#")
    ]
    if not lines:
        raise DemoFormatError(f"{label}: holds no data lines (only blanks or comments); {_FIX}")
    delimiter = _sniff_delimiter([line for _, line in lines[:_SNIFF_LINES]])
    to_float = _number_parser(delimiter)
    fields = [_split(line, delimiter) for _, line in lines]
    has_header = _is_header(fields[0], to_float) and len(lines) > 1
    data = fields[1:] if has_header else fields
    numbers = [number for number, _ in lines][1 if has_header else 0 :]
    width = Counter(len(f) for f in data).most_common(1)[0][0]
    if has_header and len(fields[0]) != width:
        raise DemoFormatError(
            f"{label}: the header names {len(fields[0])} columns but most lines have {width} fields; {_FIX}"
        )
    names = tuple(fields[0]) if has_header else tuple(f"column {c + 1}" for c in range(width))

    rows: list[list[float]] = []
    good = np.zeros(len(data), dtype=bool)
    first_problem = ""
    for i, row_fields in enumerate(data):
        problem = ""
        if len(row_fields) != width:
            problem = f"{len(row_fields)} fields instead of {width}"
        else:
            try:
                rows.append([to_float(f) for f in row_fields])
                good[i] = True
            except ValueError:
                problem = "an empty or non-numeric field"
        if problem and not first_problem:
            first_problem = f"line {numbers[i]}, {problem}: {_shorten(lines[i + has_header][1])!r}"
    if np.count_nonzero(~good) > _MAX_MALFORMED_FRACTION * len(data):
        raise DemoFormatError(
            f"{label}: {np.count_nonzero(~good)} of {len(data)} lines are malformed or not numeric "
            f"(first: {first_problem}); {_FIX}"
        )
    return _Table(
        names=names,
        has_header=has_header,
        rows=np.asarray(rows, dtype=np.float64).reshape(len(rows), width),
        good=good,
        line_numbers=np.asarray(numbers, dtype=np.int64)[good],
        first_problem=first_problem,
    )


def _sniff_delimiter(lines: Sequence[str]) -> str | None:
    """The delimiter that splits the sample lines into the most consistent numeric fields."""
    best, best_score = _DELIMITERS[0], -1.0
    body = lines[1:] or lines  # the first line may be a header
    for delimiter in _DELIMITERS:
        to_float = _number_parser(delimiter)
        split = [_split(line, delimiter) for line in body]
        width, share = Counter(len(f) for f in split).most_common(1)[0]
        if width < 2:
            continue
        numeric = sum(_is_number(field, to_float) for f in split for field in f)
        score = share / len(split) * numeric / sum(len(f) for f in split)
        if score > best_score:
            best, best_score = delimiter, score
    return best


def _split(line: str, delimiter: str | None) -> list[str]:
    return line.split() if delimiter is None else [field.strip() for field in line.split(delimiter)]


def _number_parser(delimiter: str | None) -> Callable[[str], float]:
    """``float`` for the file's number format: with ``;`` separators a comma is a decimal point."""
    if delimiter == ";":
        return lambda field: float(field.replace(",", "."))
    return float


def _is_number(field: str, to_float: Callable[[str], float]) -> bool:
    try:
        to_float(field)
    except ValueError:
        return False
    return True


def _is_header(fields: Sequence[str], to_float: Callable[[str], float]) -> bool:
    """A header row is mostly names, not numbers."""
    return sum(not _is_number(f, to_float) for f in fields) > len(fields) / 2


def _shorten(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _name_tokens(name: str) -> set[str]:
    """Lower-case words of a column name: ``"Time [ms]"`` -> ``{"time", "ms"}``."""
    return set(re.split(r"[\s_\-\[\]\(\)/.,:]+", name.lower())) - {""}


# --- columns --------------------------------------------------------------------------------


def _time_and_index_columns(table: _Table, rate: float | None, label: str) -> tuple[int | None, set[int]]:
    """Which column holds time (None if none) and which hold sample indices."""
    if table.has_header:
        tokens = [_name_tokens(name) for name in table.names]
        timed = [
            c
            for c, words in enumerate(tokens)
            if words & _TIME_TOKENS or (words and words <= set(_UNIT_TOKENS))
        ]
        time_column = timed[0] if timed else None
        # A nameless increasing column is a written-out row index (pandas' to_csv does this).
        index_columns = {
            c
            for c, words in enumerate(tokens)
            if c != time_column and (words & _INDEX_TOKENS or (not words and _increasing(table.rows[:, c])))
        }
        return time_column, index_columns
    first = table.rows[:, 0]
    if table.width < 2 or len(first) < 3 or not _increasing(first):
        return None, set()
    scale = _time_scale(first, unit=None)
    if scale is None or (rate is not None and abs(scale[1] - rate) > _RATE_AGREEMENT * rate):
        warnings.warn(
            f"{label}: the first column increases steadily but gives no plausible rate; "
            "treating it as a sample counter, not a channel",
            stacklevel=3,
        )
        return None, {0}
    return 0, set()


def _choose_channels(table: _Table, signal: list[int], channels: int | None, label: str) -> list[int]:
    """The signal columns to keep as channels."""
    if channels is not None:
        if len(signal) < channels:
            raise DemoFormatError(
                f"{label}: {channels} channels asked for but the file has only {len(signal)} signal columns; "
                "check the channel count"
            )
        return signal[:channels]
    kept = list(signal)
    while len(kept) > 1 and _looks_like_labels(table.rows[:, kept[-1]]):
        kept.pop()
    if len(kept) < len(signal):
        dropped = ", ".join(table.names[c] for c in signal[len(kept) :])
        warnings.warn(
            f"{label}: not taking trailing {dropped} for channels (integers with few values in long runs: "
            f"labels?); {len(kept)} channels kept, give the channel count (channels=, --channels) to choose",
            stacklevel=3,
        )
    if not kept:
        raise DemoFormatError(
            f"{label}: no signal column left after the time, index and label columns; {_FIX}"
        )
    return kept


def _looks_like_labels(column: np.ndarray) -> bool:
    """Integers with few distinct values that stay constant for long runs."""
    finite = column[np.isfinite(column)]
    if len(finite) == 0 or not np.all(finite == np.round(finite)):
        return False
    changes = int(np.count_nonzero(np.diff(finite)))
    return len(np.unique(finite)) <= _LABEL_MAX_DISTINCT and (changes + 1) * _LABEL_MIN_MEAN_RUN <= len(
        finite
    )


def _increasing(values: np.ndarray) -> bool:
    """Never decreasing, and rising on at least half the steps (batched timestamps repeat)."""
    steps = np.diff(values)
    return bool(np.all(steps >= 0) and np.count_nonzero(steps > 0) >= len(steps) / 2)


# --- time -----------------------------------------------------------------------------------


def _time_unit(name: str) -> str | None:
    """The unit a column name states, if any."""
    units = {_UNIT_TOKENS[token] for token in _name_tokens(name) if token in _UNIT_TOKENS}
    return units.pop() if len(units) == 1 else None


def _time_scale(times: np.ndarray, unit: str | None) -> tuple[str, float] | None:
    """The unit of a time column and the mean sample rate [Hz] it implies.

    With ``unit`` None, the one unit of s, ms, us, ns giving a plausible EMG rate, if any.
    """
    span = float(times[-1] - times[0])
    if span <= 0:
        return None
    for candidate in [unit] if unit is not None else list(_TIME_UNITS):
        implied = (len(times) - 1) / (span * _TIME_UNITS[candidate])
        if unit is not None or _PLAUSIBLE_RATES[0] <= implied < _PLAUSIBLE_RATES[1]:
            return candidate, implied
    return None


def _on_uniform_clock(
    table: _Table, time_column: int, signal: list[int], label: str
) -> tuple[np.ndarray, float]:
    """Samples of the ``signal`` columns on a uniform clock, and its rate [Hz], from the time column."""
    name = table.names[time_column]
    raw = table.rows[:, time_column]
    finite = np.isfinite(raw)
    raw, values = raw[finite], table.rows[finite][:, signal]
    if len(raw) < 2:
        raise DemoFormatError(f"{label}: the time column {name!r} has fewer than two valid values; {_FIX}")
    steps = np.diff(raw)
    if np.any(steps < 0):
        at = int(np.argmax(steps < 0)) + 1
        line = int(table.line_numbers[finite][at])
        raise DemoFormatError(
            f"{label}: the time column {name!r} goes back in time at line {line} "
            f"({raw[at - 1]:g} then {raw[at]:g}); sort the samples by time"
        )
    scale = _time_scale(raw, _time_unit(name))
    if scale is None:
        raise DemoFormatError(
            f"{label}: the time column {name!r} spans {raw[-1] - raw[0]:g} for {len(raw)} samples, "
            "which is no plausible EMG rate in s, ms, us or ns; name the unit in the header (e.g. time_ms)"
        )
    unit, rate = scale
    seconds = (raw - raw[0]) * _TIME_UNITS[unit]
    if np.any(steps == 0):
        # Batched delivery: the timestamps say when a batch arrived, the order says the rest.
        return values, rate
    mean_period = seconds[-1] / (len(seconds) - 1)
    if np.max(np.abs(seconds - np.arange(len(seconds)) * mean_period)) <= _UNIFORM_TOLERANCE * mean_period:
        return values, rate
    # Gaps (lost samples) or jitter: the typical step, fitted to a whole number of periods.
    period = seconds[-1] / max(1, round(seconds[-1] / float(np.median(np.diff(seconds)))))
    clock = np.arange(int(np.floor(seconds[-1] / period + 1e-9)) + 1) * period
    warnings.warn(
        f"{label}: irregular timestamps (largest gap {np.max(np.diff(seconds)) * 1e3:.1f} ms); "
        f"resampled onto a uniform {1 / period:.1f} Hz clock",
        stacklevel=3,
    )
    resampled = np.column_stack([np.interp(clock, seconds, values[:, c]) for c in range(values.shape[1])])
    return resampled, 1.0 / period


def _fill_nonfinite(values: np.ndarray, names: Sequence[str], n_gaps: int, label: str) -> np.ndarray:
    """Interpolate over NaN and infinite values; refuse a NaN-ridden recording.

    ``n_gaps`` rows of NaN are malformed lines kept as gaps, not bad values, and do not
    count towards the NaN-ridden limit.
    """
    bad = ~np.isfinite(values)
    n_bad_values = int(np.count_nonzero(bad)) - n_gaps * values.shape[1]
    counted = values.size - n_gaps * values.shape[1]
    if n_bad_values > _MAX_NONFINITE_FRACTION * counted:
        raise DemoFormatError(
            f"{label}: {100 * n_bad_values / counted:.0f}% of the EMG values are NaN or infinite; "
            "re-export the recording (a dead channel can be left out with channels=)"
        )
    if not bad.any():
        return values
    filled = values.copy()
    samples = np.arange(len(values))
    for c, name in enumerate(names):
        ok = ~bad[:, c]
        if not ok.any():
            raise DemoFormatError(f"{label}: channel {name!r} holds no finite value; {_FIX}")
        filled[:, c] = np.interp(samples, samples[ok], values[ok, c])
    if n_bad_values:
        warnings.warn(f"{label}: {n_bad_values} NaN or infinite values interpolated over", stacklevel=3)
    return filled
