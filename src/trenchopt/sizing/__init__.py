"""Sizing: the parametric NLP (problem), integer search, results, relaxation and the GP bound."""
