"""Hypothesis strategies from an OpenAPI 3.1 document (the app's own `app.openapi()`): for each operation,
requests whose path, query, header parameters and JSON body follow the documented schemas — and, mixed in,
requests that break them (a wrong type, a value out of range, arbitrary JSON, bytes that are not JSON).

A small JSON Schema → strategy translation covering what FastAPI and pydantic emit: $ref, anyOf/oneOf/allOf,
const, enum, type (or a list of types), number and integer bounds (exclusive too), string length and pattern,
arrays (items, prefixItems, minItems/maxItems), objects (properties, required, additionalProperties,
propertyNames). Unknown keywords are ignored.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from urllib.parse import quote

from hypothesis import strategies as st

BIG = 1e12

any_json = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-(2 ** 63), max_value=2 ** 63)
    | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=30),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=12), children, max_size=4),
    max_leaves=10)

# header values must be sendable at all: printable ASCII (h11 refuses control characters and surrounding blanks)
header_text = st.text(alphabet=st.characters(min_codepoint=0x20, max_codepoint=0x7E), max_size=260)
# path and query values: anything, including what tries to leave a folder or confuse a parser
nasty_text = st.one_of(
    st.text(max_size=40),
    st.sampled_from(["", ".", "..", "../..", "../../woundsim.db", "%2e%2e", "%00", "a/b", "/etc/passwd", "\\..\\",
                     "0", "-1", "1e309", "NaN", "null", "true", "[]", "{}", " ", "x" * 400, "é", "☃",
                     "00000000-0000-0000-0000-000000000000", "-" * 36, "F" * 36]))


@dataclass
class Request:
    method: str
    path: str                                   # the template, e.g. /jobs/{job_id}
    url: str                                    # filled in and percent-encoded
    params: list[tuple[str, str]] = field(default_factory=list)
    headers: dict[str, str] = field(default_factory=dict)
    content: bytes | None = None
    conforming: bool = True                     # every part drawn from its schema

    def __repr__(self) -> str:                  # what hypothesis prints for a failing example
        body = None if self.content is None else self.content[:300]
        return (f"Request({self.method} {self.url} params={self.params} headers={self.headers} body={body!r} "
                f"conforming={self.conforming})")


class Strategies:
    def __init__(self, doc: dict, examples: dict[str, list] | None = None):
        self.doc = doc
        self.components = doc.get("components", {}).get("schemas", {})
        self.examples = examples or {}          # parameter name → known good values (ids of real jobs, …)
        self._refs: dict[str, st.SearchStrategy] = {}

    # ---- JSON Schema → values ------------------------------------------------------------------
    def from_schema(self, s) -> st.SearchStrategy:
        if s is True or s is None or s == {}:
            return any_json
        if s is False:
            return st.nothing()
        if "$ref" in s:
            name = s["$ref"].rsplit("/", 1)[1]
            if name not in self._refs:
                self._refs[name] = st.deferred(lambda: self.from_schema(self.components[name]))
            return self._refs[name]
        if "const" in s:
            return st.just(s["const"])
        if "enum" in s:
            return st.sampled_from(s["enum"])
        rest = {k: v for k, v in s.items() if k not in ("anyOf", "oneOf", "allOf", "discriminator", "default",
                                                        "title", "description", "examples")}
        for key in ("anyOf", "oneOf"):
            if key in s:
                return st.one_of([self.from_schema({**rest, **sub}) for sub in s[key]])
        if "allOf" in s:
            merged = dict(rest)
            for sub in s["allOf"]:
                merged.update(self.components[sub["$ref"].rsplit("/", 1)[1]] if "$ref" in sub else sub)
            return self.from_schema(merged)
        t = s.get("type")
        if isinstance(t, list):
            return st.one_of([self.from_schema({**s, "type": one}) for one in t])
        if t is None:
            t = "object" if "properties" in s else "array" if ("items" in s or "prefixItems" in s) else None
        if t == "null":
            return st.none()
        if t == "boolean":
            return st.booleans()
        if t == "integer":
            lo, hi = s.get("minimum"), s.get("maximum")
            if "exclusiveMinimum" in s:
                lo = math.floor(s["exclusiveMinimum"]) + 1
            if "exclusiveMaximum" in s:
                hi = math.ceil(s["exclusiveMaximum"]) - 1
            return st.integers(min_value=None if lo is None else math.ceil(lo),
                               max_value=None if hi is None else math.floor(hi))
        if t == "number":
            lo = s.get("minimum", s.get("exclusiveMinimum"))
            hi = s.get("maximum", s.get("exclusiveMaximum"))
            floats = st.floats(min_value=-BIG if lo is None else lo, max_value=BIG if hi is None else hi,
                               exclude_min="exclusiveMinimum" in s, exclude_max="exclusiveMaximum" in s,
                               allow_nan=False, allow_infinity=False)
            return floats
        if t == "string":
            lo, hi = s.get("minLength", 0), s.get("maxLength")
            if "pattern" in s:
                return st.from_regex(s["pattern"], fullmatch=True).filter(
                    lambda v: len(v) >= lo and (hi is None or len(v) <= hi))
            return st.text(min_size=lo, max_size=min(hi, 60) if hi is not None else 60)
        if t == "array":
            if "prefixItems" in s:
                return st.tuples(*[self.from_schema(p) for p in s["prefixItems"]]).map(list)
            lo = s.get("minItems", 0)
            hi = s.get("maxItems", lo + 4)
            return st.lists(self.from_schema(s.get("items", True)), min_size=lo, max_size=min(hi, lo + 4))
        if t == "object":
            props = s.get("properties", {})
            required = set(s.get("required", ()))
            fixed = st.fixed_dictionaries({k: self.from_schema(v) for k, v in props.items() if k in required},
                                          optional={k: self.from_schema(v) for k, v in props.items()
                                                    if k not in required})
            extra = s.get("additionalProperties", not props)
            if extra is False:
                return fixed
            keys = self.from_schema(s["propertyNames"]) if "propertyNames" in s else st.text(max_size=12)
            more = st.dictionaries(keys.filter(lambda k: k not in props), self.from_schema(extra), max_size=3)
            return st.tuples(fixed, more).map(lambda pair: {**pair[1], **pair[0]})
        return any_json

    def resolve(self, s) -> dict:
        """The schema behind a $ref; of an anyOf/oneOf, its first object alternative (or s itself)."""
        if isinstance(s, dict) and "$ref" in s:
            return self.resolve(self.components[s["$ref"].rsplit("/", 1)[1]])
        if isinstance(s, dict):
            for key in ("anyOf", "oneOf"):
                for sub in s.get(key, ()):
                    r = self.resolve(sub)
                    if "properties" in r:
                        return r
        return s if isinstance(s, dict) else {}

    def near(self, s, example) -> st.SearchStrategy:
        """A known good value with a few of its properties, at any depth, drawn from the schema instead: mostly
        still valid, so requests get past validation into the route's own logic."""
        r = self.resolve(s)
        if not (isinstance(example, dict) and "properties" in r):
            return st.just(example)

        @st.composite
        def draw(draw_):
            out = dict(example)
            for key, sub in r["properties"].items():
                how = draw_(st.sampled_from(["keep"] * 8 + ["schema", "near"]))
                if how == "schema":
                    out[key] = draw_(self.from_schema(sub))
                elif how == "near" and key in example:
                    out[key] = draw_(self.near(sub, example[key]))
            return out
        return draw()

    def broken(self, s, example=None) -> st.SearchStrategy:
        """A value that conforms, except in one place: a property (at any depth) replaced by arbitrary JSON,
        or a bound overstepped."""
        base = self.from_schema(s) if example is None else st.one_of(self.near(s, example), self.from_schema(s))

        @st.composite
        def draw(draw_):
            return draw_(_mutate(draw_(base)))
        return draw()

    # ---- requests --------------------------------------------------------------------------------
    def operations(self) -> list[tuple[str, str, dict]]:
        return [(method.upper(), path, op) for path, ops in self.doc["paths"].items()
                for method, op in ops.items() if method in ("get", "post", "put", "patch", "delete")]

    def request(self, method: str, path: str, op: dict) -> st.SearchStrategy:
        """Requests of one operation. Each parameter: a known example (half the time, where there are any), a
        value of its schema, or (a third or a quarter of the time) a nasty string; optional ones are left out half
        the time. The body: an example with a
        few fields changed, a value of its schema, one broken in one place, any JSON, bytes, or none."""
        @st.composite
        def draw(draw_):
            conforming = True
            url = path
            params, headers = [], {}
            for p in op.get("parameters", []):
                name, where, schema = p["name"], p["in"], p.get("schema", {})
                if where != "path" and not p.get("required") and draw_(st.booleans()):
                    continue
                how = draw_(st.sampled_from((["example"] * 2 if name in self.examples else ["schema"]) + ["schema"]
                                            + ["nasty"]))
                if how == "example":
                    value = draw_(st.sampled_from(self.examples[name]))
                elif how == "schema":
                    value = draw_(self.from_schema(schema))
                else:
                    conforming = False
                    value = draw_(header_text if where == "header" else nasty_text)
                if where == "path":
                    url = url.replace("{" + name + "}", quote(_text(value), safe="/" if name == "name" else ""))
                elif where == "query":
                    for v in (value if isinstance(value, list) else [value]):
                        if v is not None:
                            params.append((name, _text(v)))
                elif where == "header" and value is not None:
                    text = _text(value)
                    if not all(0x20 <= ord(ch) <= 0x7E for ch in text):
                        conforming = False
                        text = draw_(header_text)
                    headers[name] = text.strip(" \t")     # h11 sends no value with surrounding blanks
            if any(seg in (".", "..") for seg in url.split("/")):
                conforming = False          # the client resolves dot segments: the request goes to another route
            if draw_(st.integers(0, 9)) == 0:
                params.append((draw_(st.text(max_size=8)), draw_(nasty_text)))
            content = None
            body = op.get("requestBody")
            if body is not None:
                schema = ((body.get("content") or {}).get("application/json") or {}).get("schema", True)
                example = self.examples.get("body " + path)
                kind = draw_(st.sampled_from((["example"] * 3 if example is not None else [])
                                             + ["schema", "schema", "broken", "broken", "json", "bytes", "none"]))
                if kind == "none":
                    conforming = conforming and not body.get("required")
                elif kind == "bytes":
                    conforming = False
                    content = draw_(st.binary(max_size=200))
                else:
                    if kind not in ("schema", "example"):
                        conforming = False
                    strategy = {"example": lambda: self.near(schema, example),
                                "schema": lambda: self.from_schema(schema),
                                "broken": lambda: self.broken(schema, example), "json": lambda: any_json}[kind]()
                    content = json.dumps(draw_(strategy)).encode()
                headers["Content-Type"] = draw_(st.sampled_from(
                    ["application/json"] * 6 + ["text/plain", "application/x-www-form-urlencoded",
                                                "application/json; charset=utf-8"]))
            return Request(method, path, url, params, headers, content, conforming)
        return draw()


def _text(value) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    return json.dumps(value)


def _mutate(value) -> st.SearchStrategy:
    """Replace one node of a JSON value (at any depth) by arbitrary JSON or an extreme number."""
    extreme = st.sampled_from([-1, 0, -1e300, 1e300, 2 ** 63, -(2 ** 63), "", "x" * 300, [], {}, None, True])
    replacement = st.one_of(any_json, extreme)
    if isinstance(value, dict) and value:
        @st.composite
        def in_dict(draw_):
            key = draw_(st.sampled_from(sorted(value)))
            if draw_(st.booleans()):
                return {**value, key: draw_(_mutate(value[key]))}
            return {**value, key: draw_(replacement)}
        return in_dict()
    if isinstance(value, list) and value:
        @st.composite
        def in_list(draw_):
            i = draw_(st.integers(0, len(value) - 1))
            return value[:i] + [draw_(_mutate(value[i]))] + value[i + 1:]
        return in_list()
    return replacement
