"""Resolved motion force control on Drake."""
