"""Method plugins: each file holds one method family's parameter plan and weighting rule."""
