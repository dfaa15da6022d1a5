"""Results and result files of a case a real worker ran: links, media types, and no way out of the job folder."""
from __future__ import annotations

import json
import os

import pytest
from sqlalchemy import update

from app import queue as q
from app.models import results
from service_helpers import TINY_SCENE, client_for, drain, make_settings

EXPECTED_TYPES = {
    "result.vtkhdf": "application/x-hdf5",
    "summary.json": "application/json",
    "web/manifest.json": "application/json",
    "web/step_0000.vtp": "application/xml",
    "plots/depth.png": "image/png",
    "plots/depth.svg": "image/svg+xml",
}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """One case submitted over the API and run by a real worker (spawned solver process, test executor)."""
    from service_helpers import HERE, fake_estimate
    import sys
    from app import estimates
    sys.path.insert(0, str(HERE))
    saved = estimates.estimate
    estimates.estimate = fake_estimate
    tmp = tmp_path_factory.mktemp("files")
    s = make_settings(tmp)
    with client_for(s) as c:
        jid = c.post("/processes/penetration/execution", json={"inputs": {**TINY_SCENE, "title": "chunks=2"}}).json()[
            "jobID"]
        drain(s)
        yield c, s, jid
    estimates.estimate = saved


def test_results_hold_the_summary_and_link_every_file(finished):
    c, s, jid = finished
    job = c.get(f"/jobs/{jid}").json()
    assert (job["status"], job["progress"], job["eta_s"]) == ("successful", 100, 0.0)
    assert job["effects"] == [{"name": "rigid_projectile", "on": True, "reason": "test executor"}]   # from the run
    assert any(link["rel"].endswith("/results") for link in job["links"])
    r = c.get(f"/jobs/{jid}/results")
    assert r.status_code == 200
    body = r.json()
    assert body["headline"]["depth_of_penetration_mm"] == 3.0
    assert body["histories"]["depth_mm"] == [1.5, 3.0]
    assert body["timings"] == {"wall_s": 0.04}
    files = {f["name"]: f for f in body["files"]}
    assert {n: f["type"] for n, f in files.items()} == EXPECTED_TYPES
    assert files["result.vtkhdf"]["role"] == "result" and files["web/manifest.json"]["role"] == "manifest"
    assert files["result.vtkhdf"]["description"] == "temporal VTKHDF result"     # what summary.json said
    assert all(f["href"] == f"/jobs/{jid}/files/{n}" for n, f in files.items())
    assert {link["href"] for link in body["links"]} >= {f["href"] for f in files.values()}


def test_every_file_downloads_with_its_media_type(finished):
    c, s, jid = finished
    root = s.results_dir / q.get_job(c.app.state.engine, jid)["result_dir"]
    for name, media in EXPECTED_TYPES.items():
        r = c.get(f"/jobs/{jid}/files/{name}")
        assert r.status_code == 200, name
        assert r.headers["content-type"].split(";")[0] == media
        assert r.content == (root / name).read_bytes()
        assert r.headers["x-content-type-options"] == "nosniff"
        assert "sandbox" in r.headers["content-security-policy"]
    assert json.loads(c.get(f"/jobs/{jid}/files/web/manifest.json").content)["files"] == ["step_0000.vtp"]
    part = c.get(f"/jobs/{jid}/files/result.vtkhdf", headers={"Range": "bytes=1-3"})
    assert part.status_code == 206 and part.content == b"HDF"


@pytest.mark.parametrize("name", [
    "%2e%2e/%2e%2e/woundsim.db",
    "..%2f..%2fwoundsim.db",
    "%2e%2e%2f%2e%2e%2f%2e%2e%2fetc%2fpasswd",
    "web%2Fmanifest.json",
    "%2Fetc%2Fpasswd",
    "/etc/passwd",
    "..%5c..%5cwoundsim.db",
    "web/..%2F..%2Fsummary.json",
    "%2e/summary.json",
    "web//manifest.json",
    "summary.json%00.png",
    "nope.json",
])
def test_names_that_leave_the_job_folder_are_404(finished, name):
    c, s, jid = finished
    r = c.get(f"/jobs/{jid}/files/{name}")
    assert r.status_code == 404
    assert r.headers["content-type"].startswith("application/problem+json")
    assert r.json()["title"] == "no such file"           # the file route itself refused it


def test_only_listed_regular_files_inside_the_folder_are_served(finished):
    c, s, jid = finished
    e = c.app.state.engine
    root = s.results_dir / q.get_job(e, jid)["result_dir"]
    (root / "late.txt").write_text("written after the job finished")
    assert c.get(f"/jobs/{jid}/files/late.txt").status_code == 404
    os.symlink(s.data_dir / "woundsim.db", root / "evil.json")
    listed = q.get_result(e, jid)["files"]
    with e.begin() as conn:        # even a tampered listing cannot lead outside the folder
        conn.execute(update(results).where(results.c.job_id == jid).values(
            files=listed + [{"name": "evil.json", "size": 1, "media_type": "application/json"}]))
    try:
        assert c.get(f"/jobs/{jid}/files/evil.json").status_code == 404
    finally:
        with e.begin() as conn:
            conn.execute(update(results).where(results.c.job_id == jid).values(files=listed))


def test_files_of_an_unfinished_job_are_404(sqlite_settings, fake_estimator):
    with client_for(sqlite_settings) as c:
        jid = c.post("/processes/penetration/execution", json={"inputs": TINY_SCENE}).json()["jobID"]
        assert c.get(f"/jobs/{jid}/files/summary.json").status_code == 404
        assert c.get(f"/jobs/{jid}/results").json()["jobStatus"] == "accepted"
