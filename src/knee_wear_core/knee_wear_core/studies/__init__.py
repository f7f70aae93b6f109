"""Many runs and what they are measured against: sensitivity sweeps (plan, store, cluster, table),
scoring a run against a measured bag (measured, compare) and one HTML page of it all (page).

Above run/: a study is runs of the pipeline."""
