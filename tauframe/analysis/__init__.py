"""Looking at results: theory, ground truth, tau evaluation, plots and reports."""
