"""The colour table and its GRNN (report Sec. 3.1): the network against a direct Nadaraya-Watson computation,
table look-up, the file format and its errors, samples from the simulator and from painted PNG masks,
classification of rendered frames, and the set_colour_table command over a real dock."""

from __future__ import annotations

import struct
import subprocess
import sys
import threading
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from player.__main__ import build_core
from player.dock import Dock
from player.vision.colour_table import (
    DEFAULT_TABLE_PATH,
    HEADER_SIZE,
    RADIUS_LEVELS,
    RING_CELLS,
    ColourTable,
    ColourTableError,
    cell_centres,
    pixel_radius,
    radius_level,
)
from player.vision.colours import DISPLAY_RGB, NUM_COLOURS, Colour
from player.vision.grnn import ColourSamples, GrnnConfigError, GrnnParams, class_scores, decide, train_table
from protocol.framing import Connection
from protocol.messages import PLAYER_STREAMS, Command, CommandResult
from sim.body import SimBody
from sim.config import SimConfig
from sim.labels import Label
from station.calibration.accuracy import Confusion
from station.calibration.masks import MaskError, mask_path, samples_from_files, samples_from_mask
from station.calibration.samples import SimFrameSource
from station.calibration.training import calibrate

pytestmark = pytest.mark.timeout(180)


def random_samples(n: int, seed: int) -> ColourSamples:
    rng = np.random.default_rng(seed)
    return ColourSamples(
        rng.integers(0, 256, (n, 3), dtype=np.uint8),
        rng.random(n).astype(np.float32),
        rng.integers(0, NUM_COLOURS, n).astype(np.uint8),
    )


def direct_scores(samples: ColourSamples, params: GrnnParams, points: np.ndarray) -> np.ndarray:
    """Nadaraya-Watson class sums straight from the definition: points (M x 4: Y, U, V, radius) -> M x classes."""
    x = np.concatenate([samples.yuv.astype(np.float64), samples.radius[:, None].astype(np.float64)], axis=1)
    t = (points[:, None, :] - x[None, :, :]) / params.sigmas
    kernel = np.exp(-0.5 * (t**2).sum(axis=-1)) * (np.abs(t) <= params.cutoff).all(axis=-1)
    return np.stack([kernel[:, samples.colour == c].sum(axis=1) for c in range(NUM_COLOURS)], axis=1)


# --- the GRNN ---------------------------------------------------------------------------


@pytest.mark.parametrize("cutoff", [3.0, float("inf")], ids=["truncated", "gaussian"])
def test_grnn_matches_a_direct_nadaraya_watson_computation(cutoff):
    samples = random_samples(150, seed=1)
    params = GrnnParams(sigma_y=20.0, sigma_u=8.0, sigma_v=8.0, sigma_radius=0.2, cutoff=cutoff, min_weight=0.05)
    scores = class_scores(samples, params)
    rng = np.random.default_rng(2)
    cells = rng.integers(0, [16, 64, 64, RADIUS_LEVELS], (3000, 4))
    # and the cells under the samples themselves, where the scores are largest
    near = np.stack([samples.yuv[:, 0] >> 4, samples.yuv[:, 1] >> 2, samples.yuv[:, 2] >> 2,
                     radius_level(samples.radius, RADIUS_LEVELS)], axis=1)
    cells = np.concatenate([cells, near])
    yc, uc, vc, rc = cell_centres(RADIUS_LEVELS)
    points = np.stack([yc[cells[:, 0]], uc[cells[:, 1]], vc[cells[:, 2]], rc[cells[:, 3]]], axis=1)
    expected = direct_scores(samples, params, points)
    got = scores[cells[:, 0], cells[:, 1], cells[:, 2], cells[:, 3]]
    np.testing.assert_allclose(got, expected, rtol=1e-4, atol=1e-6)
    assert expected.max() > 0.5, "the test reaches cells with real weight"

    # The table is the argmax of the class sums, UNKNOWN where the total is below min_weight.
    table = ColourTable(decide(scores, params.min_weight))
    want = np.where(expected.sum(axis=1) >= params.min_weight, expected.argmax(axis=1), Colour.UNKNOWN)
    sorted_scores = np.sort(expected, axis=1)
    clear = sorted_scores[:, -1] - sorted_scores[:, -2] > 1e-3  # no near-ties
    clear &= np.abs(expected.sum(axis=1) - params.min_weight) > 1e-3
    got_cells = table.cells[cells[:, 3], cells[:, 0], cells[:, 1], cells[:, 2]]
    np.testing.assert_array_equal(got_cells[clear], want[clear])


def test_grnn_without_radius_ignores_it_and_equals_the_direct_sum_over_yuv():
    samples = random_samples(100, seed=3)
    params = GrnnParams(sigma_y=24.0, sigma_u=10.0, sigma_v=10.0, cutoff=3.0)
    scores = class_scores(samples, params, radius_levels=1)
    assert scores.shape == (16, 64, 64, 1, NUM_COLOURS)
    cells = np.random.default_rng(4).integers(0, [16, 64, 64], (2000, 3))
    yc, uc, vc, _ = cell_centres(1)
    points = np.stack([yc[cells[:, 0]], uc[cells[:, 1]], vc[cells[:, 2]]], axis=1)
    x = samples.yuv.astype(np.float64)
    t = (points[:, None, :] - x[None]) / params.sigmas[:3]
    kernel = np.exp(-0.5 * (t**2).sum(axis=-1)) * (np.abs(t) <= params.cutoff).all(axis=-1)
    expected = np.stack([kernel[:, samples.colour == c].sum(axis=1) for c in range(NUM_COLOURS)], axis=1)
    np.testing.assert_allclose(scores[cells[:, 0], cells[:, 1], cells[:, 2], 0], expected, rtol=1e-4, atol=1e-6)


def test_training_separates_clusters_and_leaves_unseen_colours_unknown():
    rng = np.random.default_rng(5)
    centres = {Colour.GREEN: (90, 100, 90), Colour.ORANGE: (140, 80, 200), Colour.SKYBLUE: (150, 190, 70)}
    parts = []
    for colour, centre in centres.items():
        yuv = np.clip(rng.normal(centre, 3.0, (400, 3)), 0, 255).astype(np.uint8)
        parts.append(ColourSamples(yuv, rng.random(400).astype(np.float32), np.full(400, colour, np.uint8)))
    table = train_table(ColourSamples.concat(parts), GrnnParams())
    for colour, centre in centres.items():
        image = np.full((10, 12, 3), centre, np.uint8)
        assert (table.classify(image) == colour).all()
    far = np.full((4, 4, 3), (250, 20, 20), np.uint8)  # nothing was ever seen near this colour
    assert (table.classify(far) == Colour.UNKNOWN).all()


def test_balanced_samples_spread_over_the_classes():
    colour = np.repeat(np.array([1, 2, 3], np.uint8), [10_000, 300, 50])
    n = len(colour)
    samples = ColourSamples(np.zeros((n, 3), np.uint8), np.zeros(n, np.float32), colour)
    counts = samples.balanced(3000, np.random.default_rng(0)).counts()
    assert counts[3] == 50 and counts[2] == 300 and counts[1] == 3000 - 350


def test_grnn_parameters_file_errors_name_the_file_and_key(tmp_path):
    assert GrnnParams.load() == GrnnParams.load(Path("player/config/grnn.toml"))
    bad = tmp_path / "grnn.toml"
    for text, fragment in [
        ("[grnn]\nsigma_y = -1.0\n", "grnn.sigma_y: must be in"),
        ("[grnn]\nsigma_q = 1.0\n", "grnn.sigma_q: unknown key"),
        ("[grnn]\nsigma_u = 'wide'\n", "grnn.sigma_u: must be a number"),
        ("[grnn\n", "not valid TOML"),
        ("[other]\n", "missing [grnn] table"),
    ]:
        bad.write_text(text)
        with pytest.raises(GrnnConfigError) as err:
            GrnnParams.load(bad)
        assert str(bad) in str(err.value) and fragment in str(err.value)


# --- the table ----------------------------------------------------------------------------


def test_radius_is_the_normalised_distance_from_the_centre():
    r = pixel_radius(208, 160)
    assert r.shape == (160, 208)
    assert r.min() < 0.01 and r[0, 0] == pytest.approx(1.0) and r[-1, -1] == pytest.approx(1.0)
    assert r[80, 0] == pytest.approx(103.5 / np.hypot(103.5, 79.5), abs=1e-3)  # middle of the left border
    levels = radius_level(r, RADIUS_LEVELS)
    assert levels.min() == 0 and levels.max() == RADIUS_LEVELS - 1 and levels[0, 0] == RADIUS_LEVELS - 1
    assert radius_level(np.array([0.0, 0.124, 0.125, 0.99, 1.0]), 8).tolist() == [0, 0, 1, 7, 7]


@pytest.mark.parametrize("levels", [RADIUS_LEVELS, 1])
def test_classify_looks_up_the_top_bits_of_yuv_and_the_radius_level(levels):
    rng = np.random.default_rng(6)
    cells = rng.integers(0, NUM_COLOURS, (levels, 16, 64, 64)).astype(np.uint8)
    table = ColourTable(cells)
    assert table.nbytes == levels * 64 * 1024  # 512 KiB with the radius, 64 KiB without (erratum 12)
    image = rng.integers(0, 256, (160, 208, 3), dtype=np.uint8)
    image[0, 0] = (255, 255, 255)  # the last cell of the outermost ring
    ring = radius_level(pixel_radius(208, 160), levels)
    expected = cells[ring, image[..., 0] >> 4, image[..., 1] >> 2, image[..., 2] >> 2]
    np.testing.assert_array_equal(table.classify(image), expected)
    out = np.empty((160, 208), np.uint8)
    assert table.classify(image[:, :, :], out=out) is out
    with pytest.raises(ValueError, match="H x W x 3 uint8"):
        table.classify(image[..., 0])
    with pytest.raises(ValueError, match="H x W x 3 uint8"):
        table.classify(image.astype(np.float32))


@pytest.mark.parametrize("levels", [RADIUS_LEVELS, 1])
def test_save_and_load_round_trip(tmp_path, levels):
    cells = np.random.default_rng(7).integers(0, NUM_COLOURS, (levels, 16, 64, 64)).astype(np.uint8)
    table = ColourTable(cells)
    path = tmp_path / "t.ctab"
    table.save(path)
    assert path.stat().st_size == HEADER_SIZE + levels * RING_CELLS
    loaded = ColourTable.load(path)
    assert loaded == table and loaded.radius_levels == levels and loaded.checksum == table.checksum


def _header(data: bytes, **changes: int) -> bytes:
    fields = list(struct.unpack_from("<8sHHHHHHHHII", data))
    names = ["magic", "version", "header", "y", "u", "v", "radius", "classes", "reserved", "size", "crc"]
    for key, value in changes.items():
        fields[names.index(key)] = value
    return struct.pack("<8sHHHHHHHHII", *fields) + data[HEADER_SIZE:]


def test_bad_table_files_give_a_clear_error_naming_the_file(tmp_path):
    good = ColourTable.uniform(Colour.GREEN).to_bytes()
    payload = bytearray(good)
    payload[HEADER_SIZE + 1000] ^= 0x01
    wrong_values = bytearray(good)
    wrong_values[HEADER_SIZE + 5] = 200
    wrong_values = _header(bytes(wrong_values), crc=zlib.crc32(bytes(wrong_values[HEADER_SIZE:])))
    cases = {
        "corrupt": (bytes(payload), "checksum mismatch"),
        "truncated": (good[: HEADER_SIZE + 1000], "truncated: 1000 of 524288 payload bytes"),
        "header-only-part": (good[:10], "truncated: 10 bytes"),
        "empty": (b"", "truncated: 0 bytes"),
        "wrong-magic": (b"PNG\r\n\x1a\n\x00" + good[8:], "not a colour table"),
        "wrong-dimensions": (_header(good, u=32), "wrong dimensions Y x U x V = 16 x 32 x 64"),
        "wrong-radius": (_header(good, radius=4), "4 radius levels, expected 8"),
        "wrong-classes": (_header(good, classes=10), "10 colour classes"),
        "wrong-size": (_header(good, size=1234), "header payload size 1234"),
        "wrong-version": (_header(good, version=7), "format version 7"),
        "trailing": (good + b"extra", "5 bytes of trailing data"),
        "bad-values": (wrong_values, "cell value 200 is not a Colour"),
    }
    for name, (data, fragment) in cases.items():
        path = tmp_path / f"{name}.ctab"
        path.write_bytes(data)
        with pytest.raises(ColourTableError) as err:
            ColourTable.load(path)
        message = str(err.value)
        assert str(path) in message and fragment in message, f"{name}: {message}"
        assert isinstance(err.value, ValueError)
    with pytest.raises(ColourTableError, match="cannot read"):
        ColourTable.load(tmp_path / "missing.ctab")


def test_the_shipped_table_loads_and_classifies_a_rendered_frame():
    table = ColourTable.load(DEFAULT_TABLE_PATH)
    assert table.radius_levels == RADIUS_LEVELS and table.nbytes == 512 * 1024
    with SimBody(SimConfig(seed=11)) as body:
        body.place_robot(-1.5, 0.0, 0.0)
        body.place_ball(-1.0, 0.0)
        frame = body.read()
        colours = table.classify(frame.image)
        labels = body.labels
    assert (colours[labels == Label.FIELD] == Colour.GREEN).mean() > 0.95
    assert (colours[labels == Label.BALL] == Colour.ORANGE).mean() > 0.9


def test_confusion_counts_precision_and_recall():
    truth = np.array([[1, 1, 1, 3], [3, 3, 0, 0]], np.uint8)
    predicted = np.array([[1, 1, 3, 3], [3, 0, 0, 0]], np.uint8)
    c = Confusion.of(truth, predicted)
    assert c.total == 8 and c.accuracy == pytest.approx(6 / 8)
    assert c.matrix[Colour.GREEN, Colour.ORANGE] == 1 and c.matrix[Colour.ORANGE, Colour.UNKNOWN] == 1
    assert c.recall(Colour.GREEN) == pytest.approx(2 / 3) and c.precision(Colour.GREEN) == 1.0
    assert c.precision(Colour.ORANGE) == pytest.approx(2 / 3) and c.recall(Colour.ORANGE) == pytest.approx(2 / 3)
    assert np.isnan(c.recall(Colour.PINK)) and np.isnan(c.precision(Colour.PINK))
    assert (c + c).total == 16
    rows = {r[0]: r for r in c.rows(short=True)}
    assert rows["gre"][1:] == ["0", "67", "0", "33", "0", "0", "0", "0", "0"] and rows["pin"][1] == "-"
    assert "accuracy 75.00% of 8 pixels" in c.text()


# --- samples and training on rendered frames ------------------------------------------------


@pytest.fixture(scope="module")
def rendered():
    """Frames to train on and held-out frames from another seed (other poses, other noise)."""
    with SimFrameSource(seed=21) as source:
        train = source.frames(24)
    with SimFrameSource(seed=1021) as source:
        test = source.frames(12)
    return train, test


def test_a_table_trained_on_rendered_frames_classifies_objects_mostly_right(rendered):
    train, test = rendered
    result = calibrate(train, test, samples=4000, params=GrnnParams())
    assert result.samples == 4000
    assert result.confusion.accuracy > 0.95
    # Per object (sim label), the share of its pixels given its colour: generous, not a benchmark.
    want = {
        Label.FIELD: Colour.GREEN, Label.LINE: Colour.WHITE, Label.BALL: Colour.ORANGE,
        Label.GOAL_YELLOW: Colour.YELLOW, Label.GOAL_SKYBLUE: Colour.SKYBLUE, Label.BEACON_PINK: Colour.PINK,
        Label.BEACON_YELLOW: Colour.YELLOW, Label.BEACON_SKYBLUE: Colour.SKYBLUE, Label.BEACON_WHITE: Colour.WHITE,
    }
    hits = {label: [0, 0] for label in want}
    for frame in test:
        classified = result.table.classify(frame.yuv)
        for label, colour in want.items():
            mask = frame.labels == label
            hits[label][0] += int((classified[mask] == colour).sum())
            hits[label][1] += int(mask.sum())
    seen = {label: good / total for label, (good, total) in hits.items() if total >= 50}
    assert {Label.FIELD, Label.LINE, Label.BALL, Label.BEACON_PINK} <= set(seen), f"too few pixels: {hits}"
    for label, share in seen.items():
        assert share > 0.85, f"{label.name}: only {share:.1%} of its pixels classified {want[label].name}"


def test_samples_from_a_painted_mask_png(tmp_path):
    rng = np.random.default_rng(8)
    rgb = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)
    mask = np.zeros((40, 50, 4), np.uint8)  # transparent: ignored
    mask[0:10, :, :3], mask[0:10, :, 3] = DISPLAY_RGB[Colour.ORANGE], 255
    mask[10:15, 0:20, :3], mask[10:15, 0:20, 3] = DISPLAY_RGB[Colour.GREEN], 255
    mask[20:30, :, :3], mask[20:30, :, 3] = (12, 34, 56), 255  # not a class colour: ignored
    mask[30:35, :, :3], mask[30:35, :, 3] = DISPLAY_RGB[Colour.UNKNOWN], 255  # unknown: ignored
    mask[35:40, :, :3] = DISPLAY_RGB[Colour.PINK]  # painted but alpha 0: ignored
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(mask_path(image)), cv2.cvtColor(mask, cv2.COLOR_RGBA2BGRA))
    samples = samples_from_files(image)
    counts = samples.counts()
    assert counts[Colour.ORANGE] == 500 and counts[Colour.GREEN] == 100 and counts.sum() == 600
    yuv = cv2.cvtColor(rgb, cv2.COLOR_RGB2YUV)
    np.testing.assert_array_equal(samples.yuv[samples.colour == Colour.GREEN], yuv[10:15, 0:20].reshape(-1, 3))
    radius = pixel_radius(50, 40)
    np.testing.assert_allclose(samples.radius[samples.colour == Colour.GREEN], radius[10:15, 0:20].ravel())

    # A mask of another size, a missing mask, a file that is no image: errors naming the file.
    cv2.imwrite(str(mask_path(image)), np.zeros((40, 60, 3), np.uint8))
    with pytest.raises(MaskError, match=r"frame\.mask\.png.*mask is 60 x 40 pixels but its image is 50 x 40"):
        samples_from_files(image)
    with pytest.raises(MaskError, match="no such file"):
        samples_from_files(image, tmp_path / "none.png")
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png")
    with pytest.raises(MaskError, match="junk.png: not an image"):
        samples_from_files(junk, mask_path(image))
    with pytest.raises(MaskError, match="must be the same size"):
        samples_from_mask(rgb, mask[:, :10])


# --- the player: set_colour_table over a real dock ------------------------------------------


def test_set_colour_table_over_a_real_dock_swaps_valid_tables_and_refuses_bad_ones():
    body = SimBody(SimConfig(seed=2, camera=False))
    core = build_core(body)
    assert core.colour_table == ColourTable.load(DEFAULT_TABLE_PATH), "the player starts with the shipped table"
    dock = Dock(name="p", team=1, number=2, streams=PLAYER_STREAMS, commands=core.commands.names, port=0)
    dock.start()
    core.dock = dock
    stop = threading.Event()
    thread = threading.Thread(target=core.run, args=(stop.is_set,), daemon=True)
    thread.start()
    conn = Connection.connect("127.0.0.1", dock.port)
    try:
        welcome = conn.client_handshake("station", "pytest")
        assert "set_colour_table" in welcome.commands

        def call(command_id: int, args: dict) -> CommandResult:
            conn.send(Command(command_id, "set_colour_table", args))
            while True:
                message = conn.receive(timeout=20.0).message
                if isinstance(message, CommandResult) and message.id == command_id:
                    return message

        new = ColourTable.uniform(Colour.PINK, radius_levels=1)
        result = call(1, {"data": new.to_bytes()})
        assert result.ok, result.text
        assert "64 KiB" in result.text and result.value["radius_levels"] == 1
        assert core.colour_table == new

        corrupt = bytearray(ColourTable.uniform(Colour.GREEN).to_bytes())
        corrupt[-1] ^= 0xFF
        result = call(2, {"data": bytes(corrupt)})
        assert not result.ok and "checksum mismatch" in result.text and "set_colour_table data" in result.text
        result = call(3, {"data": "not bytes"})
        assert not result.ok and "expected bytes" in result.text
        result = call(4, {})
        assert not result.ok and "data" in result.text
        assert core.colour_table == new, "a refused table leaves the old one in place"
        assert thread.is_alive()
    finally:
        conn.close()
        stop.set()
        thread.join(10)
        dock.stop()
        body.close()


# --- command-line tools -----------------------------------------------------------------------


def test_cli_trains_a_table_and_checks_files(tmp_path):
    out = tmp_path / "trained.ctab"
    run = subprocess.run(
        [sys.executable, "-m", "station.cli", "colour-table", "train", "--frames", "6", "--test-frames", "3",
         "--samples", "2000", "--out", str(out)],
        capture_output=True, text=True, timeout=150,
    )
    assert run.returncode == 0, run.stderr
    assert "accuracy" in run.stdout and "confusion" in run.stdout and f"wrote {out}" in run.stdout
    assert ColourTable.load(out).radius_levels == RADIUS_LEVELS

    check = subprocess.run([sys.executable, "-m", "station.cli", "colour-table", "check", str(out)],
                           capture_output=True, text=True, timeout=60)
    assert check.returncode == 0 and "512 KiB" in check.stdout
    out.write_bytes(out.read_bytes()[:5000])
    check = subprocess.run([sys.executable, "-m", "station.cli", "colour-table", "check", str(out)],
                           capture_output=True, text=True, timeout=60)
    assert check.returncode == 1 and str(out) in check.stderr and "truncated" in check.stderr

    player = subprocess.run([sys.executable, "-m", "player", "--sim", "--colour-table", str(out)],
                            capture_output=True, text=True, timeout=60)
    assert player.returncode == 2 and str(out) in player.stderr and "truncated" in player.stderr
