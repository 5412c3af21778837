"""Command-line tools at the edge of the package: ``replay`` (recording -> model and report) and
``make_sample_bags`` (the sample recordings shipped in ``bags/``)."""
