"""Pipelines that join the stages: live run, replay of a recording, the demo."""
