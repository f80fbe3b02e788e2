"""Damage diagnosis from proprioception (docs/diagnosis.md)."""
