"""planners.openmp: torch's OpenMP threads spin 10,000 turns after a region, where it can
still take effect and the user has not chosen."""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import REPO

from planners import openmp


def test_sets_the_spin_count_before_torch_loads():
    env: dict[str, str] = {}
    assert openmp.limit_spin(env, modules={}, loaded=False) == "set"
    assert env == {"GOMP_SPINCOUNT": str(openmp.SPIN)}


def test_the_users_settings_win():
    for name in openmp.USER_SETTINGS:
        env = {name: "PASSIVE" if name == "OMP_WAIT_POLICY" else "5"}
        assert openmp.limit_spin(env, modules={}, loaded=False) == "user"
        assert env == {name: env[name]} and len(env) == 1


def test_too_late_once_torch_or_a_libgomp_is_loaded():
    for modules, loaded in (({"torch": object()}, False), ({}, True)):
        env: dict[str, str] = {}
        assert openmp.limit_spin(env, modules=modules, loaded=loaded) == "late"
        assert env == {}


def test_libgomp_is_found_in_the_process_maps(tmp_path):
    maps = tmp_path / "maps"
    maps.write_text("7f00-7f01 r-xp 0 08:01 1 /usr/lib/libc.so.6\n")
    assert not openmp.libgomp_loaded(str(maps))
    maps.write_text("7f00-7f01 r-xp 0 08:01 1 /x/torch/lib/libgomp.so.1\n")
    assert openmp.libgomp_loaded(str(maps))
    assert not openmp.libgomp_loaded(str(tmp_path / "missing"))


def _child(code: str) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k not in openmp.USER_SETTINGS}
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, check=True,
                         capture_output=True, text=True).stdout
    return out.split()


def test_importing_the_packages_sets_it_in_a_fresh_process_and_torch_then_loads_libgomp():
    code = ("import os, {pkg}, torch; from planners import openmp; "
            "torch.set_num_threads(2); torch.ones(1000).sum(); "
            "print(openmp.STATE, os.environ.get('GOMP_SPINCOUNT'), openmp.libgomp_loaded())")
    for pkg in ("planners", "e2e"):
        assert _child(code.format(pkg=pkg)) == ["set", str(openmp.SPIN), "True"]
    # torch first: libgomp has read its settings already, so nothing is changed
    assert _child("import os, torch, planners; from planners import openmp; "
                  "print(openmp.STATE, os.environ.get('GOMP_SPINCOUNT'))") == ["late", "None"]
