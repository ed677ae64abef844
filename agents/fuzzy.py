"""Triangular MFs and rule-table inference for the learners: re-exported from
``biped_marl.fuzzy_sets``, the one implementation the env's Table 4 reward uses too."""

from biped_marl.fuzzy_sets import memberships, partition_scalar, table_inference_scalar

__all__ = ["memberships", "partition_scalar", "table_inference_scalar"]
