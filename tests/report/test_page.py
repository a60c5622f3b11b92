"""The scan report page (``--html``): what it holds, its size, and that it renders in a real
browser (headless Chromium driven by selenium, offline) with no JavaScript error."""

from __future__ import annotations

import base64
import gzip
import io
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from postproc.cli import main

REPO = Path(__file__).resolve().parents[2]
PART = REPO / "examples" / "parts" / "test_surface.stl"
CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


def figures_of(page: str) -> dict:
    """The figures packed in a page (gzip, base64), as plotly JSON."""
    packed = re.search(r'id="figures-gz">([^<]*)<', page).group(1)
    return json.loads(gzip.decompress(base64.b64decode(packed)))


@pytest.fixture(scope="module")
def main_page(tmp_path_factory) -> Path:
    """The page of the main job on test_surface.stl (MELFA), with its report beside it."""
    tmp = tmp_path_factory.mktemp("page")
    code = main([str(PART), "--robot", "melfa", "-q", "-o", str(tmp / "P.prg"), "--html", str(tmp / "page.html"),
                 "--report", str(tmp / "report.json"), "--trajectory", str(tmp / "traj.csv")])
    assert code == 0
    return tmp / "page.html"


@pytest.fixture(scope="module")
def simulate_page(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("sim")
    assert main(["simulate", str(REPO / "examples" / "parts" / "ski_mask.stl"), "-q",
                 "--html", str(tmp / "sim.html")]) == 0
    return tmp / "sim.html"


def test_main_page_holds_the_part_passes_robot_and_plots(main_page):
    page = main_page.read_text()
    report = json.loads((main_page.parent / "report.json").read_text())
    assert len(page.encode()) < 5e6  # the budget for test_surface
    assert "<link" not in page and " src=" not in page  # nothing fetched: the library is inside
    figs = figures_of(page)
    assert set(figs) == {"scene", "cycle", "time"}
    names = [t["name"] for t in figs["scene"]["data"]]
    assert any(n.startswith("digitized once") for n in names)
    assert "robot (links from FK)" in names and "scanner housing" in names
    assert any(n.startswith("passes (3") for n in names)
    frames = figs["scene"]["frames"]
    assert 100 <= len(frames) <= 150 and all(len(f["data"]) == 3 for f in frames)
    # the replay's last frame is the end of the trajectory, its labels the times
    steps = figs["scene"]["layout"]["sliders"][0]["steps"]
    assert float(steps[-1]["label"]) == pytest.approx(report["cycle_time_s"], abs=0.01)
    assert len({f["name"] for f in frames}) == len(frames)
    # the part's faces: every one of the 19,200 shown, in the classes' traces
    part = [t for t in figs["scene"]["data"] if t["type"] == "mesh3d" and t.get("legendgroup") == "coverage"]
    assert sum(len(t["i"]) for t in part) == 19_200
    time = figs["time"]["data"]
    joints = [t for t in time if re.fullmatch(r"J\d", t["name"])]
    assert len(joints) == 18  # 6 joints × position, velocity, acceleration
    for t in joints:  # fractions of the limits: within ±1, as the report's peaks say
        assert max(abs(v) for v in t["y"]) <= 1.0 + 1e-9
    peak_v = max(max(abs(v) for v in t["y"]) for t in joints if t["yaxis"] == "y2")
    assert peak_v == pytest.approx(max(report["peak_velocity_fraction"]), abs=0.01)
    # the robot drawn is Pinocchio's FK of the trajectory: its flange, mm, in the base frame
    from postproc.robot.arm import load_robot

    q = np.loadtxt(main_page.parent / "traj.csv", delimiter=",", skiprows=1, usecols=range(1, 7))
    flange = load_robot(report["robot_model"]).fk(q[[0, -1]])[:, :3, 3] * 1e3
    for frame, want in zip((frames[0], frames[-1]), flange):
        arm = frame["data"][0]
        assert arm["name"].startswith("robot")
        got = np.array([arm[a][7] for a in "xyz"])  # base, six joints, the flange, the scanner
        assert np.allclose(got, want, atol=0.01)
    # while the laser is on, the TCP drawn lies on the pass drawn (the part placed by part_pose)
    passes = next(t for t in figs["scene"]["data"] if t["name"].startswith("passes"))
    drawn = np.array([[x, y, z] for x, y, z in zip(passes["x"], passes["y"], passes["z"]) if x is not None])
    on = [f["data"][2] for f in frames if f["data"][2]["x"][0] != f["data"][2]["x"][1]]
    assert len(on) > 50
    for beam in on:
        tcp = np.array([beam[a][1] for a in "xyz"])
        assert np.linalg.norm(drawn - tcp, axis=1).min() < 2.0  # mm: the drawn points' spacing
    # the smallest clearance: the two nearest points, the second on the part where it is placed
    near = next(t for t in figs["scene"]["data"] if t["name"].startswith("smallest clearance"))
    p1, p2 = (np.array([near[a][i] for a in "xyz"]) for i in (0, 1))
    assert float(near["text"][0].removesuffix(" mm")) == pytest.approx(np.linalg.norm(p1 - p2), abs=0.06)
    assert np.linalg.norm(p1 - p2) >= report["min_clearance_mm"] - 0.01  # the check's is a lower bound
    import trimesh

    from postproc.geometry.mesh import load_mesh

    mesh = load_mesh(PART)
    pose = np.array(report["part_pose"])
    placed = trimesh.Trimesh(mesh.vertices * 1e3 @ pose[:3, :3].T + pose[:3, 3], mesh.faces, process=False)
    assert abs(float(trimesh.proximity.closest_point(placed, p2[None])[1][0])) < 0.05  # mm
    cycle = figs["cycle"]["data"]
    assert sum(t["x"][0] for t in cycle) == pytest.approx(report["cycle_time_s"], abs=0.01)
    assert "smallest clearance (held to)" in page and f"{report['min_clearance_mm']:.1f} mm" in page


def test_main_page_is_the_same_for_the_same_inputs(main_page, tmp_path):
    import postproc.report.page as page_module

    page_module._packed_plotly.cache_clear()  # packed again, as in a new process
    again = tmp_path / "again.html"
    assert main([str(PART), "--robot", "melfa", "-q", "-o", str(tmp_path / "P.prg"), "--html", str(again)]) == 0
    assert again.read_bytes() == main_page.read_bytes()


def test_cycle_breakdown_puts_the_moves_before_the_first_run_and_after_the_last_apart():
    from types import SimpleNamespace as Move

    from postproc.pipeline.page import cycle_breakdown

    moves = [Move(kind="link", pass_no=1, duration=0.3), Move(kind="link", pass_no=1, duration=0.2),  # from home
             Move(kind="scan", pass_no=1, duration=5.0, scan_window=(0.5, 4.5)),
             Move(kind="link", pass_no=1, duration=0.4), Move(kind="link", pass_no=2, duration=0.6),  # between
             Move(kind="scan", pass_no=2, duration=4.0, scan_window=None),
             Move(kind="link", pass_no=2, duration=0.1), Move(kind="link", pass_no=0, duration=0.7)]  # home
    out = cycle_breakdown(Move(moves=moves))
    assert out == pytest.approx({"scanning": 8.0, "run-in and run-out": 1.0, "linking": 1.0,
                                 "approach and return": 1.3})


def test_a_thin_wall_shown_simplified_keeps_its_sides_apart(monkeypatch):
    """A closed 1 mm plate: the top (scanned) and the bottom (not scannable) lie 1 mm apart, and
    each face of the display copy takes the class of a face that faces its way."""
    from types import SimpleNamespace

    import trimesh

    import postproc.pipeline.page as page_module
    from postproc.model import Mesh

    box = trimesh.creation.box((0.2, 0.15, 0.001))
    for _ in range(4):
        box = box.subdivide()
    v, f = np.asarray(box.vertices), np.asarray(box.faces)
    up = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])[:, 2]
    top = np.flatnonzero(up > 0)
    plan = SimpleNamespace(mesh=Mesh(v, f), surface=SimpleNamespace(face_ids=top), patches=())
    cov = SimpleNamespace(klass=np.ones(len(top), dtype=np.int64), face_noise=np.full(len(top), 1e-5))
    monkeypatch.setattr(page_module, "DISPLAY_FACES", 600)
    view = page_module.part_view(plan, cov, np.eye(4))
    dv, df, klass, noise = view.vertices, view.faces, view.klass, view.noise
    assert view.faces_planned == len(f) and len(df) < 0.8 * len(f)  # pyfqmr stops short of the target on a thin box
    facing = np.cross(dv[df[:, 1]] - dv[df[:, 0]], dv[df[:, 2]] - dv[df[:, 0]])[:, 2]
    assert (klass[facing > 0] == 1).all() and (klass[facing < 0] == 3).all()
    assert np.isnan(noise[facing < 0]).all()


def test_page_text_is_the_same_for_the_same_inputs(simulate_page, tmp_path):
    again = tmp_path / "again.html"
    assert main(["simulate", str(REPO / "examples" / "parts" / "ski_mask.stl"), "-q", "--html", str(again)]) == 0
    assert again.read_bytes() == simulate_page.read_bytes()
    page = simulate_page.read_text()
    assert "No robot in this job" in page and set(figures_of(page)) == {"scene"}


def test_large_parts_are_shown_simplified_and_say_so(monkeypatch, tmp_path):
    import postproc.pipeline.page as page_module

    monkeypatch.setattr(page_module, "DISPLAY_FACES", 4000)
    target = tmp_path / "p.html"
    assert main(["simulate", str(PART), "-q", "--html", str(target)]) == 0
    page = target.read_text()
    assert "The part has 19,200 faces, shown simplified to" in page
    part = [t for t in figures_of(page)["scene"]["data"] if t.get("legendgroup") == "coverage"]
    assert 3000 <= sum(len(t["i"]) for t in part) <= 4000


@pytest.mark.parametrize("argv, why", [
    (["--html", "page.txt"], "give a .html file name"),
])
def test_html_option_checks_its_name(cli, tmp_path, argv, why):
    for command in ([str(PART), "--robot", "melfa"], ["simulate", str(PART)]):
        run = cli(*command, *[a if not a.endswith(".txt") else str(tmp_path / a) for a in argv])
        assert run.code == 2 and why in run.err and run.out == ""
        assert not (tmp_path / "page.txt").exists()


# --- in a real browser --------------------------------------------------------------------

needs_browser = pytest.mark.skipif(
    CHROMIUM is None or DRIVER is None,
    reason="no headless browser here: install Debian's chromium and chromium-driver (.ci/run does)")


@pytest.fixture(scope="module")
def browser():
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is a test dependency")
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--disable-dev-shm-usage", "--window-size=1280,1000"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=opts, service=Service(DRIVER))
    driver.set_network_conditions(offline=True, latency=0, download_throughput=0, upload_throughput=0)
    yield driver
    driver.quit()


def _open(driver, page: Path) -> list[dict]:
    """Open ``page`` and wait until its figures are drawn; the console's messages."""
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get_log("browser")  # drop what an earlier page logged
    driver.get(page.resolve().as_uri())
    WebDriverWait(driver, 120).until(
        lambda d: d.execute_script("return document.body.dataset.ready === '1' || "
                                   "document.getElementById('error').textContent !== ''"))
    assert driver.find_element("id", "error").text == ""
    return driver.get_log("browser")


def _complaints(log: list[dict]) -> list[str]:
    """The console's errors and warnings, but for the software GL driver's own performance notes
    (SwiftShader's "GPU stall due to ReadPixels": not the page's)."""
    return [m["message"] for m in log
            if m["level"] in ("SEVERE", "WARNING") and "GL Driver Message" not in m["message"]]


def _picture(driver, element_id: str) -> np.ndarray:
    """(H, W, 3) pixels of an element's screenshot."""
    from PIL import Image

    element = driver.find_element("id", element_id)
    driver.execute_script("arguments[0].scrollIntoView();", element)
    return np.asarray(Image.open(io.BytesIO(element.screenshot_as_png)).convert("RGB"))


def _drawn(pixels: np.ndarray) -> float:
    """The share of pixels that are not the white background."""
    return float((pixels.min(axis=2) < 235).mean())


@needs_browser
def test_main_page_renders_offline_with_no_console_error(browser, main_page):
    assert _complaints(_open(browser, main_page)) == []
    assert browser.find_elements("css selector", "#scene canvas"), "no WebGL canvas in the 3D view"
    scene = _picture(browser, "scene")
    assert _drawn(scene) > 0.05
    green = (scene[..., 1] > 90) & (scene[..., 0] < 80) & (scene[..., 2] < 80)  # "digitized once" faces
    assert green.mean() > 0.002, "the part is not drawn in the 3D view"
    lines = browser.find_elements("css selector", "#time .scatterlayer .trace")
    assert len(lines) >= 20  # 18 joint curves, the TCP speed, the scan speed, the trigger
    assert _drawn(_picture(browser, "time")) > 0.02
    assert _drawn(_picture(browser, "cycle")) > 0.05
    # a later frame of the replay moves the robot
    robot_x = ("return document.getElementById('scene').data"
               ".find(t => t.name.startsWith('robot')).x.slice()")
    before = browser.execute_script(robot_x)
    name = figures_of(main_page.read_text())["scene"]["frames"][60]["name"]
    browser.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "Plotly.animate(document.getElementById('scene'), [arguments[0]], {mode: 'immediate',"
        " frame: {duration: 0, redraw: true}, transition: {duration: 0}}).then(() => done(true));", name)
    assert browser.execute_script(robot_x) != before


@needs_browser
def test_simulate_page_renders_with_no_console_error(browser, simulate_page):
    assert _complaints(_open(browser, simulate_page)) == []
    assert browser.find_elements("css selector", "#scene canvas")
    assert _drawn(_picture(browser, "scene")) > 0.05


@needs_browser
def test_a_page_that_cannot_draw_says_so(browser, simulate_page, tmp_path):
    """The harness can fail: figures that do not unpack leave the error on the page and the console."""
    from selenium.webdriver.support.ui import WebDriverWait

    page = simulate_page.read_text()
    broken = tmp_path / "broken.html"
    not_json = base64.b64encode(gzip.compress(b"{not json")).decode()
    broken.write_text(re.sub(r'(id="figures-gz">)[^<]*<', rf"\g<1>{not_json}<", page))
    browser.get_log("browser")
    browser.get(broken.as_uri())
    WebDriverWait(browser, 120).until(lambda d: d.find_element("id", "error").text != "")
    assert "could not be drawn" in browser.find_element("id", "error").text
    assert any(m["level"] == "SEVERE" for m in browser.get_log("browser"))
