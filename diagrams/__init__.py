"""Diagram builders."""
