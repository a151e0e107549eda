# XCSF tests (issue 3)
