"""docker-compose.yml and the Dockerfile (no Docker engine here): each command is a real entry point of the
project with valid arguments, and each environment names only settings the code reads."""
from __future__ import annotations

import argparse
import importlib
import re
import shlex
import tomllib

import pytest
import yaml

from app.settings import ENVIRONMENT
from service_helpers import REPO

SCRIPTS = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
COMPOSE = yaml.safe_load((REPO / "docker-compose.yml").read_text())
OURS = {name: svc for name, svc in COMPOSE["services"].items() if "build" in svc}


def parse_command(argv: list[str]) -> argparse.Namespace:
    """Parse argv with the parser of the console script it names (pyproject.toml [project.scripts])."""
    script, args = argv[0], argv[1:]
    assert script in SCRIPTS, f"{script!r} is not a console script of pyproject.toml ({sorted(SCRIPTS)})"
    module_name, _, func = SCRIPTS[script].partition(":")
    module = importlib.import_module(module_name)
    assert callable(getattr(module, func)), SCRIPTS[script]
    try:
        return module.build_parser().parse_args(args)
    except SystemExit as exc:
        raise AssertionError(f"{shlex.join(argv)}: invalid arguments") from exc


def test_compose_has_api_worker_postgres_and_a_shared_results_volume():
    services = COMPOSE["services"]
    assert {"api", "worker", "postgres"} <= set(services)
    assert services["postgres"]["image"].startswith("postgres:")
    for name in ("api", "worker"):
        env = services[name]["environment"]
        assert env["DATABASE_URL"].startswith("postgresql+psycopg://") and "@postgres:5432/" in env["DATABASE_URL"]
        data = env["WOUNDSIM_DATA_DIR"]
        assert f"results:{data}" in services[name]["volumes"]
    assert "results" in COMPOSE["volumes"]
    assert "ports" in services["api"] and "ports" not in services["worker"]
    assert "container_name" not in services["worker"]           # a fixed name would forbid --scale worker=N


@pytest.mark.parametrize("name", sorted(OURS))
def test_each_service_command_is_a_real_entry_point(name):
    args = parse_command(OURS[name]["command"])
    if name == "api":
        assert args.command == "serve" and args.host == "0.0.0.0" and args.workers == 0
        assert args.func.__module__ == "worker.cli"
    if name == "worker":
        assert args.processes >= 1
        assert float(OURS[name]["stop_grace_period"].rstrip("s")) > args.grace_s   # SIGTERM path has time


@pytest.mark.parametrize("name", sorted(OURS))
def test_each_service_environment_names_settings_the_code_reads(name):
    env = OURS[name]["environment"]
    unknown = set(env) - set(ENVIRONMENT)
    assert not unknown, f"{name}: {sorted(unknown)} are not read by app/settings.py"
    if name == "api":
        assert "WOUNDSIM_TOKENS" in env and ":?" in env["WOUNDSIM_TOKENS"]    # required, since it binds 0.0.0.0


def test_every_setting_is_documented_and_read_through_settings():
    source = (REPO / "app" / "settings.py").read_text()
    for var in ENVIRONMENT:
        assert f"`{var}`" in source.split('"""')[1], f"{var} is not in the settings table"
    for path in list((REPO / "app").rglob("*.py")) + list((REPO / "worker").rglob("*.py")):
        text = path.read_text()
        for var in re.findall(r"environ(?:\.get)?\(?\[?[\"']([A-Z_]+)[\"']", text):
            assert var.startswith(("NUMBA_", "OMP_", "MKL_", "OPENBLAS_")), f"{path.name} reads {var} itself"


def test_dockerfile_runs_an_entry_point_and_installs_the_project():
    text = (REPO / "Dockerfile").read_text()
    cmd = re.search(r"^CMD\s+(\[.*\])\s*$", text, re.M)
    assert cmd, "the Dockerfile needs an exec-form CMD"
    import json
    args = parse_command(json.loads(cmd.group(1)))
    assert args.command == "serve"
    assert re.search(r"^RUN pip install (-e )?\.", text, re.M)
    env_names = set(re.findall(r"\b(WOUNDSIM_[A-Z_]+|DATABASE_URL)=", text))
    assert env_names <= set(ENVIRONMENT)
    assert ".venv" in (REPO / ".dockerignore").read_text()
