"""Evaluation: Monte Carlo batches and their resumable results file (batch.py), statistics
(statistics.py), reports (reports.py), one mission's files (outputs.py) and the figures (plots.py).
"""
