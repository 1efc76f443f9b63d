"""UDM: grounded word classifiers on a VAE embedding of RGB-D features.

The library behind the workflow's rules: pure functions on DataFrames and arrays,
imported by the thin scripts in ``workflow/scripts`` and by the tests.
"""
