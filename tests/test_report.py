"""The HTML report (``motionspec report``, ``Result.report``): one self-contained page holding the task, the
solver figures, the checks, the ergonomic indices, the figures and the 3D scene (docs/report.md).

What a browser shows of it is tested in tests/test_report_browser.py; here the page's content is read as HTML.
"""

from __future__ import annotations

import base64
import copy
import re
from html.parser import HTMLParser

import pytest

from motionspec.api.report import render, viewer_script
from motionspec.api.result import Result, load_result
from motionspec.results.figures import NAMES


class Page(HTMLParser):
    """The attributes that load something (src, href), the images, the section ids and the visible text."""

    def __init__(self, text: str):
        super().__init__()
        self.links: list[str] = []
        self.images: list[dict] = []
        self.ids: list[str] = []
        self.text: list[str] = []
        self._in_script = False
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.links += [attrs[k] for k in ("src", "href") if k in attrs]
        if tag == "img":
            self.images.append(attrs)
        if "id" in attrs:
            self.ids.append(attrs["id"])
        self._in_script = tag in ("script", "style")

    def handle_endtag(self, tag):
        self._in_script = False

    def handle_data(self, data):
        if not self._in_script and data.strip():
            self.text.append(data.strip())

    @property
    def words(self) -> str:
        return " ".join(self.text)


@pytest.fixture(scope="module")
def report(solved_lift, tmp_path_factory):
    path = load_result(solved_lift).report(tmp_path_factory.mktemp("report") / "lift.html")
    return path, path.read_text(encoding="utf-8")


def test_report_is_self_contained(report):
    """Everything the page shows is inside it: every src and href is a data: URL or an anchor of the page."""
    _, text = report
    page = Page(text)
    assert page.links, "the page loads nothing at all (no figures, no scene)"
    outside = [link[:60] for link in page.links if not link.startswith(("data:", "#"))]
    assert not outside, f"the page refers to files or hosts outside itself: {outside}"
    anchors = {link[1:] for link in page.links if link.startswith("#")}
    assert anchors <= set(page.ids), f"links to sections that are not there: {anchors - set(page.ids)}"
    assert viewer_script() in text  # the bundled viewer, inlined whole


def test_report_shows_the_task_solver_checks_and_ergonomics(solved_lift, report):
    _, text = report
    words = Page(text).words
    summary = load_result(solved_lift).summary
    phase = summary.phases[0]
    assert summary.task in words
    assert f"{summary.subject.stature:.4g} m, {summary.subject.mass:.4g} kg" in words
    assert f"{phase.load_mass_kg:.4g} kg" in words
    assert f"{phase.objective:.6g}" in words and str(phase.iterations) in words
    for check in phase.checks:  # every plausibility check of the phase is a row
        assert check.name in words and check.explanation in words
    niosh = summary.ergonomics.niosh
    assert f"{niosh.lifting_index:.3g}" in words
    assert f"{round(summary.ergonomics.lumbar.peak_compression_n)} N" in words
    for joint in summary.ergonomics.strength.joints:
        assert joint in words
    assert "NOT CONVERGED" not in words
    assert "Design parameters" not in words  # the load mass is fixed in this spec


def test_report_embeds_the_figures_and_the_motion(solved_lift, report, tmp_path):
    _, text = report
    page = Page(text)
    figures = [img for img in page.images if "figure" in img.get("class", "")]
    assert [img["alt"] for img in figures] == list(NAMES)
    for img in figures:
        png = base64.b64decode(img["src"].removeprefix("data:image/png;base64,"))
        assert png.startswith(b"\x89PNG") and len(png) > 10_000
    scene = re.search(r'<model-viewer id="motion-viewer" src="data:model/gltf-binary;base64,([^"]+)"', text)
    assert scene, "no 3D view in the page"
    glb = base64.b64decode(scene.group(1))
    assert glb == load_result(solved_lift).export("glb", tmp_path / "motion.glb").read_bytes()


def _with(solved_lift, change) -> Page:
    """The report of ``solved_lift`` with its summary changed by ``change`` (the files stay as they are)."""
    raw = copy.deepcopy(load_result(solved_lift)._raw)
    change(raw)
    return Page(render(Result(solved_lift, raw)))


def test_report_of_a_free_load_mass_lists_the_design_parameters(solved_lift):
    def free(raw):
        raw["phases"][0].update(load_mass_free=True, load_mass_kg=13.37)

    page = _with(solved_lift, free)
    assert "design" in page.ids
    assert "13.37 kg (free: chosen by the optimizer)" in page.words


def test_report_of_a_failed_solve_carries_a_banner(solved_lift):
    def failed(raw):
        raw["phases"][0]["status"] = raw["status"] = "iteration_limit"

    page = _with(solved_lift, failed)
    assert "not-converged" in page.ids and "NOT CONVERGED: status iteration_limit" in page.words


def test_report_escapes_what_the_spec_names(solved_lift):
    def named(raw):
        raw["task"] = "<script>alert(1)</script>"

    page = _with(solved_lift, named)
    assert "<script>alert(1)</script>" in page.words  # shown as text, not run as a script


OFFSET_DEG = 5.0  # added to the predicted knee angle in the "measured" file
WAVE_DEG = 4.0  # amplitude of a full sine wave over the motion added to the hip angle


def write_measured(solved_lift, path):
    """A "measured" trial made from the solved lift with known errors, on a clock twice as slow and starting at
    0.3 s (normalized time must undo both): knee + 5 deg, hip + 4 deg sin(2 pi tau), the trunk pitch as is."""
    import numpy as np

    table = load_result(solved_lift).trajectory
    t = table.index.to_numpy()
    tau = (t - t[0]) / (t[-1] - t[0])
    rows = {"time": 0.3 + 2.0 * t, "knee_r": np.degrees(table["q.knee_r"].to_numpy()) + OFFSET_DEG,
            "hip_r": np.degrees(table["q.hip_r"].to_numpy()) + WAVE_DEG * np.sin(2 * np.pi * tau),
            "trunk_pitch": np.degrees(table["angle.trunk_pitch"].to_numpy()), "note": ["trial 1"] * len(t)}
    lines = [",".join(rows)] + [",".join(str(rows[c][i]) for c in rows) for i in range(len(t))]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def expected_wave_rmse() -> float:
    """The RMSE of the hip's sine on the comparison grid (101 points of normalized time)."""
    import numpy as np

    from motionspec.analysis.compare import GRID

    return float(WAVE_DEG * np.sqrt(np.mean(np.sin(2 * np.pi * GRID) ** 2)))


class Rows(HTMLParser):
    """The cells of the table with the given id, row by row."""

    def __init__(self, text: str, table_id: str):
        super().__init__()
        self.rows: list[list[str]] = []
        self._id, self._inside, self._cell = table_id, False, None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        if tag == "table" and dict(attrs).get("id") == self._id:
            self._inside = True
        elif self._inside and tag == "tr":
            self.rows.append([])
        elif self._inside and tag in ("td", "th"):
            self._cell = ""

    def handle_endtag(self, tag):
        if tag == "table":
            self._inside = False
        elif self._inside and tag in ("td", "th") and self._cell is not None:
            self.rows[-1].append(self._cell.strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


def test_report_compares_with_measured_data(solved_lift, tmp_path):
    """RMSE and r per angle as the known errors make them, the overall row, the format assumed, the overlay figure."""
    import numpy as np

    measured = write_measured(solved_lift, tmp_path / "trial.csv")
    result = load_result(solved_lift)
    (trial,) = result.compare(measured)
    assert trial.rmse_deg["knee_r"] == pytest.approx(OFFSET_DEG, abs=1e-6)
    assert trial.rmse_deg["hip_r"] == pytest.approx(expected_wave_rmse(), abs=0.05)
    assert trial.rmse_deg["trunk_pitch"] == pytest.approx(0.0, abs=1e-6)
    assert trial.pearson_r["knee_r"] == pytest.approx(1.0, abs=1e-9)
    hip = np.corrcoef(*trial.curves["hip_r"])[0, 1]  # numpy's Pearson r of the curves the metrics came from
    assert trial.pearson_r["hip_r"] == pytest.approx(hip, abs=1e-12) and hip < 1 - 1e-4

    text = result.report(tmp_path / "report.html", measured=[measured]).read_text(encoding="utf-8")
    page = Page(text)
    assert "measured" in page.ids and "#measured" in page.links
    rows = {row[0]: row[1:] for row in Rows(text, "measured-table").rows}
    assert rows["angle"] == ["trial.csv: RMSE (deg)", "r"]
    assert rows["knee_r"] == [f"{OFFSET_DEG:.2f}", "1.00"]
    assert rows["hip_r"][0] == f"{trial.rmse_deg['hip_r']:.2f}"
    assert rows["trunk_pitch"] == ["0.00", "1.00"]
    assert rows["overall"] == [f"{trial.overall_rmse_deg:.2f}", f"{trial.overall_r:.2f}"]
    assert "note" not in rows  # a text column is not an angle
    assert "read as measured angles (columns named like the DOFs), angles in degrees" in page.words
    (figure,) = [img for img in page.images if img.get("id") == "measured-figure"]
    png = base64.b64decode(figure["src"].removeprefix("data:image/png;base64,"))
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
    assert [img["alt"] for img in page.images if "figure" in img.get("class", "")] == list(NAMES)  # unchanged


def test_report_of_several_trials_gives_the_statistics_over_them(solved_lift, tmp_path):
    first = write_measured(solved_lift, tmp_path / "a.csv")
    second = tmp_path / "b.csv"
    second.write_text(first.read_text(encoding="utf-8"), encoding="utf-8")
    page = Page(render(load_result(solved_lift), measured=[first, second]))
    overall = load_result(solved_lift).compare(first)[0].overall_rmse_deg
    assert f"Overall RMSE over 2 trials: mean {overall:.2f}, median {overall:.2f}" in page.words


def test_report_refuses_a_measured_file_it_cannot_compare(solved_lift, tmp_path):
    from motionspec.analysis.compare import MeasuredDataError

    unrelated = tmp_path / "unrelated.csv"
    unrelated.write_text("time,wrist\n0,1\n1,2\n", encoding="utf-8")
    with pytest.raises(MeasuredDataError, match="no measured column matches a predicted angle"):
        load_result(solved_lift).report(tmp_path / "r.html", measured=unrelated)
    assert not (tmp_path / "r.html").exists()


def test_report_command(solved_lift, run_cli, tmp_path):
    target = tmp_path / "out.html"
    measured = write_measured(solved_lift, tmp_path / "trial.csv")
    done = run_cli("report", str(solved_lift), "-o", str(target), "--measured", str(measured))
    assert done.returncode == 0, done.stderr
    assert f"wrote {target}" in done.stdout and target.stat().st_size > 1_000_000
    rows = {row[0]: row[1:] for row in Rows(target.read_text(encoding="utf-8"), "measured-table").rows}
    assert rows["knee_r"] == [f"{OFFSET_DEG:.2f}", "1.00"]
    assert f"measured {measured}: overall RMSE {rows['overall'][0]} deg, r {rows['overall'][1]} over knee_r, hip_r, " \
           "trunk_pitch" in done.stdout
    missing = run_cli("report", str(tmp_path))
    assert missing.returncode != 0 and "no summary.json" in missing.stderr + missing.stdout
