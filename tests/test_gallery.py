"""The gallery script makes every figure of the gallery page (the other checks of the gallery are in
tests/test_docs.py; this one, which runs every paper figure's scenario, is a file of its own so that it
runs beside them)."""

from __future__ import annotations

from test_docs import _load_make, _png_size


def test_gallery_script_writes_one_png_per_figure(tmp_path):
    make = _load_make()
    assert make.main(["--quick", "--out", str(tmp_path)]) == 0
    written = sorted(p.name for p in tmp_path.glob("*.png"))
    assert written == sorted(f"{name}.png" for name in make.FIGURES.values())
    for name in written:
        # 6.4 in wide at 90 dpi, two such panels side by side where the gallery compares two runs; the
        # arena square, with the legend (what the colours and circles mean) below it
        panels = 2 if name[:-4] in make.COMPARE else 1
        width, height = _png_size(tmp_path / name)
        assert width == 576 * panels and 576 <= height <= 720, (name, width, height)
