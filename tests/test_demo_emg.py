"""read_emg_csv / write_emg_csv on the bundled real Myo recordings and on generated files."""

import warnings

import numpy as np
import pytest

from chain_of_modality.demo.emg import DEFAULT_RATE, EmgRecording, read_emg_csv, write_emg_csv
from chain_of_modality.errors import DemoFormatError
from chain_of_modality.signals import detect_force_events, emg_force


@pytest.fixture
def no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def myo_reference(path):
    """The file's numbers parsed independently: (n, 9) ints, 8 channels then the gesture label."""
    return np.array([[int(v) for v in line.split(",")] for line in path.read_text().splitlines() if line])


def test_real_myo_file_with_rate_and_channels(myo_dir, no_warnings):
    path = myo_dir / "10000-1" / "7.txt"
    recording = read_emg_csv(path, channels=8, rate=200.0)
    reference = myo_reference(path)
    assert recording.samples.shape == (len(reference), 8)
    np.testing.assert_array_equal(recording.samples, reference[:, :8])
    assert recording.rate == 200.0 and recording.rate_origin == "given"
    assert recording.channel_names == tuple(f"ch{i}" for i in range(1, 9))
    assert recording.duration == pytest.approx(len(reference) / 200.0)
    assert recording.skipped_lines == 0
    assert set(np.unique(reference[:, 8])) == {0, 7}  # the label column really was there


@pytest.mark.parametrize("session", ["10000-1/7.txt", "10000-1/0.txt", "44444-1/7.txt", "12345-1/1.txt"])
def test_default_does_not_take_the_myo_label_column_for_a_channel(myo_dir, session):
    with pytest.warns(UserWarning) as caught:
        recording = read_emg_csv(myo_dir / session)
    assert recording.n_channels == 8  # in 0.txt the label is 0 throughout: still not a channel
    assert recording.rate == DEFAULT_RATE and recording.rate_origin == "default"
    messages = " | ".join(str(w.message) for w in caught)
    assert "not taking trailing column 9 for channels" in messages
    assert f"assuming {DEFAULT_RATE:g} Hz" in messages


def test_header_and_time_column_in_ms(make_demo, no_warnings):
    # Epoch milliseconds, column named just "time": the magnitude says ms; "label" is no channel.
    spec = make_demo(emg_style="time-ms", emg_rate=200.0, emg_time_offset=1.7e9)
    recording = read_emg_csv(spec.path / "emg.csv")
    assert recording.rate == pytest.approx(200.0, rel=1e-6)
    assert recording.rate_origin == "time-column"
    assert recording.channel_names == tuple(f"emg{i}" for i in range(1, 9))
    np.testing.assert_array_equal(recording.samples, spec.emg)


def test_time_column_in_seconds_gives_the_rate(make_demo, no_warnings):
    spec = make_demo(emg_style="time-s", emg_rate=500.0, emg_channels=4, emg_label_column=False)
    recording = read_emg_csv(spec.path / "emg.csv", rate=500.0)
    assert recording.rate == pytest.approx(500.0, rel=1e-6)
    assert recording.samples.shape == (1000, 4)
    np.testing.assert_array_equal(recording.samples, spec.emg)


def test_time_column_wins_over_a_disagreeing_rate(make_demo):
    spec = make_demo(emg_style="time-s", emg_rate=500.0)
    with pytest.warns(UserWarning, match="the time column gives 500.0 Hz, not the 200 Hz given"):
        recording = read_emg_csv(spec.path / "emg.csv", rate=200.0)
    assert recording.rate == pytest.approx(500.0)


def test_header_without_time_uses_the_given_rate(make_demo, no_warnings):
    spec = make_demo(emg_style="header", emg_rate=1000.0, emg_channels=2)
    recording = read_emg_csv(spec.path / "emg.csv", rate=1000.0)
    assert recording.channel_names == ("emg1", "emg2")
    assert recording.rate_origin == "given"
    np.testing.assert_array_equal(recording.samples, spec.emg)


def test_twenty_percent_malformed_lines_warn_and_load(make_demo):
    spec = make_demo(emg_malformed_fraction=0.2)
    with pytest.warns(UserWarning, match=r"skipped 80 malformed of 400 lines \(first: line \d+, "):
        recording = read_emg_csv(spec.path / "emg.csv", channels=8, rate=200.0)
    assert recording.skipped_lines == spec.malformed_lines == 80
    # Without a time column every line is a sample period: the clock keeps all 400 samples.
    assert recording.n_samples == 400
    good = ~np.isnan(spec.emg[:, 0])
    np.testing.assert_array_equal(recording.samples[good], spec.emg[good])
    assert np.isfinite(recording.samples).all()
    # Filled samples lie between their neighbours' values.
    lows = np.minimum.accumulate(np.where(good[:, None], spec.emg, np.inf), axis=0)
    assert np.all(recording.samples[~good] >= lows[~good].min() - 1e-9)


def test_seventy_percent_malformed_lines_fail(make_demo):
    spec = make_demo(emg_malformed_fraction=0.7)
    with pytest.raises(DemoFormatError, match=r"demo/emg.csv: 280 of 400 lines are malformed or not numeric"):
        read_emg_csv(spec.path / "emg.csv", channels=8, rate=200.0)


def test_malformed_lines_with_a_time_column_are_left_out(make_demo):
    spec = make_demo(emg_style="time-s", emg_malformed_fraction=0.2, emg_label_column=False)
    with pytest.warns(UserWarning) as caught:
        recording = read_emg_csv(spec.path / "emg.csv")
    messages = " | ".join(str(w.message) for w in caught)
    assert "skipped 80 malformed of 400 lines" in messages and "their samples are left out" in messages
    assert "resampled onto a uniform 200.0 Hz clock" in messages
    assert recording.rate == pytest.approx(200.0)
    good = ~np.isnan(spec.emg[:, 0])
    last_good = np.flatnonzero(good)[-1]
    assert recording.n_samples == last_good + 1  # the clock ends at the last good timestamp
    # The uniform clock falls on the original timestamps: good samples come back exactly.
    np.testing.assert_allclose(
        recording.samples[good[: last_good + 1]], spec.emg[good][: good.sum()], atol=1e-6
    )


def test_nan_ridden_emg_fails(make_demo):
    spec = make_demo(corrupt="nan-emg")
    with pytest.raises(DemoFormatError, match=r"demo/emg.csv: \d+% of the EMG values are NaN or infinite"):
        read_emg_csv(spec.path / "emg.csv", channels=8, rate=200.0)


def test_a_few_nans_are_interpolated(tmp_path):
    path = tmp_path / "emg.csv"
    rows = [f"{i},{10 * i}" for i in range(40)]
    rows[7] = "nan,70"
    rows[20] = "20,inf"
    path.write_text("\n".join(rows))
    with pytest.warns(UserWarning, match="2 NaN or infinite values interpolated over"):
        recording = read_emg_csv(path, rate=100.0)
    np.testing.assert_allclose(recording.samples[:, 0], np.arange(40))
    np.testing.assert_allclose(recording.samples[:, 1], 10 * np.arange(40))


def test_non_numeric_emg_fails(make_demo):
    spec = make_demo(corrupt="text-emg")
    with pytest.raises(
        DemoFormatError,
        match=r"demo/emg.csv: 399 of 399 lines are malformed or not numeric \(first: line 2, ",
    ):
        read_emg_csv(spec.path / "emg.csv")


def test_empty_files_fail(make_demo, tmp_path):
    spec = make_demo(corrupt="empty-emg")
    with pytest.raises(DemoFormatError, match="demo/emg.csv: file is empty"):
        read_emg_csv(spec.path / "emg.csv")
    blank = tmp_path / "blank.csv"
    blank.write_text("\n# recorded with nothing attached\n\n")
    with pytest.raises(DemoFormatError, match="blank.csv: holds no data lines"):
        read_emg_csv(blank)
    with pytest.raises(DemoFormatError, match="missing.csv: no such file"):
        read_emg_csv(tmp_path / "missing.csv")


@pytest.mark.parametrize(
    "text",
    [
        "a;b\n1,5;-2\n3;4,25\n-1;0\n",  # semicolons with decimal commas
        "a\tb\n1.5\t-2\n3\t4.25\n-1\t0\n",
        "a   b\n1.5  -2\n3    4.25\n-1   0\n",
        "a, b\n1.5, -2\n3, 4.25\n-1, 0\n",
    ],
)
def test_delimiters_are_sniffed(tmp_path, text, no_warnings):
    path = tmp_path / "emg.txt"
    path.write_text(text)
    recording = read_emg_csv(path, rate=100.0)
    assert recording.channel_names == ("a", "b")
    np.testing.assert_array_equal(recording.samples, [[1.5, -2], [3, 4.25], [-1, 0]])


def test_more_channels_than_the_file_has_fail(myo_dir):
    with pytest.raises(DemoFormatError, match="16 channels asked for but the file has only 9 signal columns"):
        read_emg_csv(myo_dir / "10000-1" / "7.txt", channels=16, rate=200.0)


def test_time_going_back_fails(tmp_path):
    path = tmp_path / "emg.csv"
    path.write_text("t,a\n0.000,1\n0.005,2\n0.004,3\n0.010,4\n")
    with pytest.raises(DemoFormatError, match=r"emg.csv: the time column 't' goes back in time at line 4"):
        read_emg_csv(path)


def test_batched_timestamps_fix_only_the_rate(tmp_path, no_warnings):
    # Bluetooth armbands deliver samples in batches that share one arrival time.
    n = 400
    values = np.arange(n) % 17
    stamps = np.floor(np.arange(n) / 4) * 4 / 200.0
    path = tmp_path / "emg.csv"
    path.write_text(
        "timestamp,emg\n" + "".join(f"{t:.4f},{v}\n" for t, v in zip(stamps, values, strict=True))
    )
    recording = read_emg_csv(path)
    assert recording.rate == pytest.approx((n - 1) / stamps[-1])
    np.testing.assert_array_equal(recording.samples[:, 0], values)


def test_write_then_read_round_trip(tmp_path, no_warnings):
    rng = np.random.default_rng(1)
    original = EmgRecording(rng.normal(0, 1e-4, (777, 3)), 2148.1481, ("biceps", "triceps", "forearm"))
    write_emg_csv(original, tmp_path / "emg.csv")
    recording = read_emg_csv(tmp_path / "emg.csv")
    assert recording.channel_names == original.channel_names
    assert recording.rate == pytest.approx(original.rate, rel=1e-6)
    np.testing.assert_allclose(recording.samples, original.samples, rtol=1e-8)


def test_bad_arguments_are_value_errors(myo_dir):
    with pytest.raises(ValueError, match="channels must be at least 1"):
        read_emg_csv(myo_dir / "10000-1" / "7.txt", channels=0)
    with pytest.raises(ValueError, match="rate must be a positive number"):
        read_emg_csv(myo_dir / "10000-1" / "7.txt", rate=-200)


def test_sample_counter_is_not_a_channel_or_a_clock(tmp_path):
    rng = np.random.default_rng(2)
    values = rng.integers(-100, 100, (300, 2))
    path = tmp_path / "emg.csv"
    path.write_text("".join(f"{i},{a},{b}\n" for i, (a, b) in enumerate(values)))
    with pytest.warns(UserWarning, match="treating it as a sample counter, not a channel"):
        recording = read_emg_csv(path, rate=200.0)
    assert recording.rate == 200.0 and recording.rate_origin == "given"
    np.testing.assert_array_equal(recording.samples, values)


def test_written_out_row_index_is_dropped(tmp_path, no_warnings):
    # pandas' DataFrame.to_csv() writes the row index as a first column with an empty name.
    path = tmp_path / "emg.csv"
    path.write_text(",flexor,extensor\n0,5,-3\n1,7,2\n2,-1,0\n3,4,4\n")
    recording = read_emg_csv(path, rate=1000.0)
    assert recording.channel_names == ("flexor", "extensor")
    np.testing.assert_array_equal(recording.samples, [[5, -3], [7, 2], [-1, 0], [4, 4]])


def test_header_disagreeing_with_the_lines_fails(tmp_path):
    path = tmp_path / "emg.csv"
    path.write_text("a,b,c\n1,2\n3,4\n5,6\n")
    with pytest.raises(DemoFormatError, match="the header names 3 columns but most lines have 2 fields"):
        read_emg_csv(path, rate=100.0)


# --- the malformed lines of real Myo files ------------------------------------------------------

# Each kind of damage the real myo-readings files show, applied to one line of a real fist recording:
# a field lost or doubled, an empty field, a trailing comma (an empty tenth field after the label),
# a line cut short where the file ends.
MYO_DAMAGE = {
    "a field lost": lambda line: line.rsplit(",", 2)[0] + "," + line.rsplit(",", 1)[1],
    "a field doubled": lambda line: line.split(",", 1)[0] + "," + line,
    "an empty field": lambda line: ",".join(["", *line.split(",")[1:]]),
    "a trailing comma": lambda line: line + ",",
}


@pytest.mark.parametrize("kind", list(MYO_DAMAGE))
def test_real_myo_lines_damaged_are_counted_skipped_and_filled(myo_dir, tmp_path, kind):
    lines = (myo_dir / "10000-1" / "7.txt").read_text().splitlines()
    damaged_at = list(range(100, len(lines), 997))
    for at in damaged_at:
        lines[at] = MYO_DAMAGE[kind](lines[at])
    path = tmp_path / "7.txt"
    path.write_text("\r\n".join(lines) + "\r\n")  # Windows line ends, as some of the real files have
    with pytest.warns(UserWarning, match=rf"skipped {len(damaged_at)} malformed of {len(lines)} lines"):
        recording = read_emg_csv(path, channels=8, rate=200.0)
    reference = myo_reference(myo_dir / "10000-1" / "7.txt")[:, :8]
    good = np.ones(len(lines), dtype=bool)
    good[damaged_at] = False
    assert recording.skipped_lines == len(damaged_at) and recording.n_samples == len(lines)
    np.testing.assert_array_equal(recording.samples[good], reference[good])
    # A damaged line is filled between its neighbours, not taken from its shifted fields.
    expected = (reference[np.array(damaged_at) - 1] + reference[np.array(damaged_at) + 1]) / 2
    np.testing.assert_allclose(recording.samples[damaged_at], expected)
    # The fist's six contractions are all still found, and nothing more.
    assert len(detect_force_events(emg_force(recording.samples, recording.rate, 30.0))) == 6


def test_real_myo_file_cut_mid_line_keeps_every_whole_line(myo_dir, tmp_path):
    text = (myo_dir / "12345-1" / "7.txt").read_text()
    whole = text.splitlines()
    path = tmp_path / "7.txt"
    path.write_text("\n".join(whole) + "\n" + whole[-1][:7])  # the recording stopped while writing
    with pytest.warns(UserWarning, match=rf"skipped 1 malformed of {len(whole) + 1} lines \(first: line "):
        recording = read_emg_csv(path, channels=8, rate=200.0)
    reference = myo_reference(myo_dir / "12345-1" / "7.txt")[:, :8]
    np.testing.assert_array_equal(recording.samples[: len(whole)], reference)
    # The cut line at the very end is filled from the last whole one.
    np.testing.assert_array_equal(recording.samples[-1], recording.samples[-2])
