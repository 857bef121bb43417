"""Meshcat replays: self-contained HTML that loads its scene and animation in Chromium."""

import json
import re
import shutil
import subprocess

import pytest

from manipulation.replay import record_trial_html

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=800,600",
]
# Collects script errors from the first moment, then reports what the viewer built.
CATCH = (
    "<script>window.__errors=[];addEventListener('error',e=>__errors.push(String(e.message)));"
    "addEventListener('unhandledrejection',e=>__errors.push(String(e.reason)));</script>"
)
PROBE = (
    "<script>setTimeout(()=>{const r={errors:window.__errors};try{const v=window.viewer;"
    "let n=0;v.scene.traverse(()=>n++);r.nodes=n;r.duration=v.animator.duration;"
    "r.actions=v.animator.actions.length;"
    # The animated paths (root to object) and what each animates.
    "r.tracks={};for(const a of v.animator.actions){let p=[],o=a.getRoot();"
    "while(o){p.unshift(o.name);o=o.parent}"
    "r.tracks[p.join('/')]=a.getClip().tracks.map(t=>t.name).join(',')}"
    "r.camera=[v.camera.position.x,v.camera.position.y,v.camera.position.z];"
    # Render one frame and count the colours of a thumbnail of the WebGL canvas.
    "v.renderer.render(v.scene,v.camera);const g=document.createElement('canvas');"
    "g.width=64;g.height=48;const x=g.getContext('2d');"
    "x.drawImage(v.renderer.domElement,0,0,64,48);const d=x.getImageData(0,0,64,48).data;"
    "const c=new Set();for(let i=0;i<d.length;i+=4)c.add((d[i]>>3)+','+(d[i+1]>>3)+','+"
    "(d[i+2]>>3));r.colours=c.size}catch(e){r.probe_error=String(e)}"
    "document.title=JSON.stringify(r)},2500)</script>"
)


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "trial.html"
    record, written = record_trial_html(path, "isolated", "apple", "VS-90", 0)
    return record, written


def test_replay_is_one_self_contained_file(replay):
    record, path = replay
    html = path.read_text()
    assert path.stat().st_size > 1_000_000  # the viewer's JavaScript is inlined
    assert not re.search(r"<script[^>]+src=", html), "no external scripts"


@pytest.mark.skipif(
    CHROMIUM is None,
    reason="Debian's chromium is not installed (make test "
    "installs it with apt-get where it can; run `apt-get install chromium`)",
)
def test_replay_loads_scene_and_animation_in_headless_chromium(replay, tmp_path):
    record, path = replay
    html = path.read_text()
    head = html.index("<head>") + len("<head>")
    tail = html.rindex("</body>")
    probe = tmp_path / "probe.html"
    probe.write_text(html[:head] + CATCH + html[head:tail] + PROBE + html[tail:])
    out = subprocess.run(
        [
            CHROMIUM,
            *FLAGS,
            f"--user-data-dir={tmp_path / 'profile'}",
            "--virtual-time-budget=6000",
            "--dump-dom",
            probe.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    title = re.search(r"<title>(.*?)</title>", out.stdout, re.S)
    assert title, out.stderr[-2000:]
    report = json.loads(title.group(1).replace("&quot;", '"'))
    assert report.get("errors") == [] and "probe_error" not in report, report
    assert report["nodes"] > 20  # arm links, fork, plate, food, ...
    assert report["actions"] > 0  # animated objects
    assert report["duration"] == pytest.approx(record.sim_time_s, abs=0.05)
    assert report["colours"] > 30  # a rendered scene, not a blank canvas
    tracks = report["tracks"]
    # Drake's ContactVisualizer arrows survive the recording (the food on the plate).
    assert any("contact_forces/hydroelastic" in p and "force_C_W" in p for p in tracks), tracks
    for tine in ("tine_0", "tine_1", "tine_2", "tine_3"):
        base = f"Scene/tine_state/{tine}"
        assert ".position" in tracks[base]  # the marker follows the tine tip
        for state in ("free", "inside", "released"):  # its state as colour
            assert tracks[f"{base}/{state}"] == ".visible"
        assert ".scale" in tracks[f"{base}/force/cylinder"]  # its force as an arrow
    # Framed on the plate (three.js is y-up: Drake's (x, y, z) is (x, z, -y) there).
    x, up, minus_y = report["camera"]
    plate = (0.0, -0.40, 0.02)
    distance = ((x - plate[0]) ** 2 + (-minus_y - plate[1]) ** 2 + (up - plate[2]) ** 2) ** 0.5
    assert distance < 0.5, report["camera"]


def test_the_replay_records_the_trial_run_trial_runs(replay):
    """The replay builds its own diagram with the visualizers; the physics is the same."""
    from manipulation.execute import run_trial

    record, _ = replay
    plain = run_trial("isolated", "apple", "VS-90", 0)
    keys = ("success", "reason", "peak_force_n", "insert_depth_mm", "final_height_mm", "events")
    assert {k: getattr(record, k) for k in keys} == {k: getattr(plain, k) for k in keys}
