"""Gain schedules: gains per body region, their files, runs and switching."""
