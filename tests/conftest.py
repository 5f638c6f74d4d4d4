"""Shared fixtures: each shipped law is derived once per test session."""

from __future__ import annotations

import functools

import pytest

import derive


@functools.lru_cache(maxsize=None)
def model_of(name: str):
    return derive.derive(derive.load_law(name))


@pytest.fixture(scope="session")
def models():
    return model_of


SHIPPED = tuple(derive.shipped_laws())
