"""Analyses: one entry point each (simulate, solve_static, modes)."""
