"""The statistics the report draws on: across tasks (:mod:`robench.stats.aggregate`: IQM,
mean, P(improvement), performance profiles, stratified bootstrap) and for claims
(:mod:`robench.stats.inference`: one-sided bootstrap p-values, Holm, the renormalised
bootstrap, the ART slope, coverage). Pure numpy.

They sit apart from the trial core, so that the core's source hash (the key of a running
trial's checkpoints) covers only what computes a trial: mending a bootstrap voids no
checkpoint.
"""
