"""Data files (geometries, drone profiles, sites, scenarios, autopilot parameters).

This folder ships inside the wheel as ``aim_mav.params``; it holds no code.
"""
