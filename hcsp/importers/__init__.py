"""Importers: problem sets written for other planners, turned into hcsp scene files."""
