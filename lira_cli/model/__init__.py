"""The task, scene and plan models (a public contract), their files and JSON Schemas."""
