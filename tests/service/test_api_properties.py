"""Property tests of submission: an out-of-range value in any numeric scene field is refused with 422 naming
that field and nothing is queued; no request body, however odd, makes the API answer 5xx."""
from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from app import queue as q
from service_helpers import TINY_SCENE, client_for, make_settings

EXEC = "/processes/penetration/execution"


def numeric_fields() -> list[tuple[tuple[str, ...], dict]]:
    """(path, schema) of every bounded number in the scene schema, nested objects included."""
    from solver.scene import Scene
    schema = Scene.model_json_schema()
    defs = schema["$defs"]
    out = []

    def walk(props, path):
        for name, prop in props.items():
            options = prop.get("anyOf", [prop])
            for opt in options:
                if "$ref" in opt:
                    target = defs[opt["$ref"].rsplit("/", 1)[1]]
                    if "properties" in target and target.get("title") == "Block":
                        walk(target["properties"], path + (name,))
                elif opt.get("type") in ("number", "integer") and any(
                        k in opt for k in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")):
                    out.append((path + (name,), opt))
    walk(schema["properties"], ())
    return out


FIELDS = numeric_fields()


def outside(schema: dict) -> st.SearchStrategy:
    lows, highs = [], []
    if "minimum" in schema:
        lows.append(st.floats(max_value=schema["minimum"], exclude_max=True, allow_nan=False, min_value=-1e12))
    if "exclusiveMinimum" in schema:
        lows.append(st.floats(max_value=schema["exclusiveMinimum"], allow_nan=False, min_value=-1e12))
    if "maximum" in schema:
        highs.append(st.floats(min_value=schema["maximum"], exclude_min=True, allow_nan=False, max_value=1e12))
    if "exclusiveMaximum" in schema:
        highs.append(st.floats(min_value=schema["exclusiveMaximum"], allow_nan=False, max_value=1e12))
    return st.one_of(*lows, *highs)


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    from app import estimates
    from service_helpers import fake_estimate
    saved, estimates.estimate = estimates.estimate, fake_estimate
    with client_for(make_settings(tmp_path_factory.mktemp("props"))) as c:
        yield c
    estimates.estimate = saved


def test_the_schema_has_bounded_numbers():
    names = {".".join(p) for p, _ in FIELDS}
    assert {"impact_velocity_m_s", "yaw_deg", "block.length_mm", "block.width_mm", "end_time_ms"} <= names


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_out_of_range_numbers_are_422_naming_the_field(client, data):
    path, schema = data.draw(st.sampled_from(FIELDS), label="field")
    value = data.draw(outside(schema), label="value")
    scene = {**TINY_SCENE, "block": dict(TINY_SCENE["block"])}
    target = scene
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    before = q.list_jobs(client.app.state.engine, None)[1]
    r = client.post(EXEC, json={"inputs": scene})
    assert r.status_code == 422, (path, value, r.text)
    assert r.headers["content-type"].startswith("application/problem+json")
    named = [e["field"] for e in r.json()["errors"]]
    assert "inputs." + ".".join(path) in named, (path, value, named)
    assert q.list_jobs(client.app.state.engine, None)[1] == before


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=12), children, max_size=4),
    max_leaves=12)
scene_keys = st.sampled_from(sorted(TINY_SCENE) + ["projectile", "effects", "outputs", "yaw_deg", "title"])


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(body=st.one_of(json_values, st.fixed_dictionaries({"inputs": st.dictionaries(scene_keys, json_values)})))
def test_no_body_makes_the_api_fail(client, body):
    before = q.list_jobs(client.app.state.engine, None)[1]
    raw = json.dumps(body)                    # NaN and Infinity included, as Python's JSON parser accepts them
    r = client.post(EXEC, content=raw, headers={"Content-Type": "application/json"})
    assert r.status_code < 500, r.text
    if r.status_code != 201:
        assert r.headers["content-type"].startswith("application/problem+json")
        assert r.json()["status"] == r.status_code
        assert q.list_jobs(client.app.state.engine, None)[1] == before


@pytest.mark.parametrize("field, value", [("impact_offset_mm", [float("nan"), 0.0]),
                                          ("impact_offset_mm", [0.0, float("inf")]),
                                          ("impact_velocity_m_s", float("nan"))])
def test_non_finite_numbers_are_refused(client, field, value):
    raw = json.dumps({"inputs": {**TINY_SCENE, field: value}})
    r = client.post(EXEC, content=raw, headers={"Content-Type": "application/json"})
    assert r.status_code == 422 and any(field in e["field"] + e["message"] for e in r.json()["errors"]), r.text
    r = client.post("/estimates", content=json.dumps({**TINY_SCENE, field: value}),
                    headers={"Content-Type": "application/json"})
    assert r.status_code == 422 and any(field in e["field"] + e["message"] for e in r.json()["errors"]), r.text
