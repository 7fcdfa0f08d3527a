"""planners.allocator: glibc's settings that keep freed memory for reuse."""

from __future__ import annotations

import pytest

from planners import allocator


class FakeLibc:
    def __init__(self, answer: int = 1) -> None:
        self.calls: list[tuple[int, int]] = []
        self.answer = answer

    def mallopt(self, param: int, value: int) -> int:
        self.calls.append((param, value))
        return self.answer


def test_keeps_freed_memory_with_glibcs_two_settings(monkeypatch):
    monkeypatch.delenv(allocator.ENV, raising=False)
    libc = FakeLibc()
    assert allocator.keep_freed_memory(libc)
    assert dict(libc.calls) == {-3: 32 * 2**20, -1: 512 * 2**20}  # mmap, then trim threshold


def test_the_environment_or_a_refusal_leaves_the_defaults(monkeypatch):
    monkeypatch.setenv(allocator.ENV, "0")
    libc = FakeLibc()
    assert not allocator.keep_freed_memory(libc) and libc.calls == []
    monkeypatch.delenv(allocator.ENV)
    assert not allocator.keep_freed_memory(FakeLibc(answer=0))  # mallopt said no


def test_this_machines_libc_takes_them_and_the_defaults_back():
    if allocator._libc() is None:
        pytest.skip("not glibc: nothing to set (keep_freed_memory returns False there)")
    assert allocator.set_allocator(allocator.KEEP)
    assert allocator.set_allocator(allocator.DEFAULTS)
