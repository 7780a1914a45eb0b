"""tapcell movie on small DEM runs: a frame per jammed state, each grain drawn in the
shade of the side the compute gave it, the coupled cell's halves marked, an MP4."""

import shutil

import numpy as np
import pytest

from tapcell.cli import main
from tapcell.dem.runfolder import RunFolder
from tapcell.pipeline.movie import FRONT, REAR, frame_states, make_movie


def _rgb(hex_colour):
    return np.array([int(hex_colour[k:k + 2], 16) / 255 for k in (1, 3, 5)])


def test_a_frame_per_jammed_state_in_the_shades_of_the_sides(pure_run, tmp_path):
    import matplotlib.image as mpimg
    run = RunFolder(pure_run)
    result = make_movie(pure_run, tmp_path / "movie", mp4=False)
    assert len(result["frames"]) == len(run.table["tap"]) == 5     # taps 0..4
    assert result["taps"] == [0, 1, 2, 3, 4]
    layout = result["layout"]
    tap, positions, _, side = frame_states(run)[-1]
    image = mpimg.imread(result["frames"][-1])[:, :, :3]
    assert image.shape[:2] == layout.pixels[::-1]
    checked = 0
    for (x, _, z), s in zip(positions, side):
        if not (1.0 < x < layout.length - 1.0):
            continue                       # grains across the periodic edge: drawn twice
        col, row = layout.pixel(x, z)
        expected = _rgb(REAR if s == 1 else FRONT)
        np.testing.assert_allclose(image[row, col], expected, atol=0.02)
        checked += 1
    assert checked > 500 and set(side) == {0, 1}


def test_a_coupled_runs_movie_is_an_mp4_with_its_halves(coupled_run, tmp_path, capsys):
    if shutil.which("ffmpeg") is None:
        pytest.fail("ffmpeg is not installed (scripts/setup.sh installs it)")
    out = tmp_path / "movie"
    assert main(["movie", str(coupled_run), "--out", str(out), "--color", "group"]) == 0
    captured = capsys.readouterr()
    assert "movie: frame 5/5 (tap 4)" in captured.err           # progress per frame
    assert (out / "movie.mp4").stat().st_size > 1000
    assert sorted(p.name for p in out.glob("frame_*.png")) == [f"frame_{k:04d}.png"
                                                               for k in range(5)]
    # made again with fewer taps: no frame of the earlier movie is left
    assert main(["movie", str(coupled_run), "--out", str(out), "--last", "2",
                 "--frames-only", "--quiet"]) == 0
    assert len(list(out.glob("frame_*.png"))) == 3


def test_bad_movie_arguments_are_named(pure_run, tmp_path, capsys):
    assert main(["movie", str(tmp_path)]) == 2
    assert "no cell.txt" in capsys.readouterr().err
    assert main(["movie", str(pure_run), "--first", "3", "--last", "1"]) == 2
    assert "--last 1 is before --first 3" in capsys.readouterr().err
    assert main(["movie", str(pure_run), "--first", "9", "--frames-only",
                 "--out", str(tmp_path / "m")]) == 2
    assert "the first tap asked, 9, is outside" in capsys.readouterr().err
    # an end beyond the run is refused, never clipped to what there is
    assert main(["movie", str(pure_run), "--last", "99", "--frames-only",
                 "--out", str(tmp_path / "m")]) == 2
    assert "the last tap asked, 99, is outside" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()
