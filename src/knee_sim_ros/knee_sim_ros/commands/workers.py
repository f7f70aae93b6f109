"""The contact worker processes of `knee-sim run` and `simulate`, started early.

The commands make them right after importing the engines and before anything starts a thread:
forked then (knee_wear_core.run.parallel.start_method), the workers begin with the engines imported
and build their joint while the command sets up, so they are warm by the first cycle.
"""


class EarlyPool:
    """with EarlyPool(args) as early: ... pool = early.match(config) ...: closed at the end."""

    def __init__(self, args):
        from knee_wear_core.run.parallel import DEFAULT_WORKERS, MAX_WORKERS, ContactPool
        workers = DEFAULT_WORKERS  # --set contact_workers=N (the last one) overrides it
        for item in args.set:
            name, _, text = item.partition('=')
            if name == 'contact_workers' and text.isdigit():
                workers = int(text)
        # out of range: start none, and let the config refuse the value with its message
        self.pool = ContactPool(workers) if 0 < workers <= MAX_WORKERS else None

    def match(self, config):
        """This pool if the config wants as many workers (a params file may want another)."""
        wanted = config.contact_workers
        if (self.pool.workers if self.pool else 0) != wanted:
            from knee_wear_core.run.pipeline import contact_pool
            self.close()
            self.pool = contact_pool(config)
        elif self.pool is not None:
            from knee_wear_core.run.pipeline import joint_recipe
            self.pool.warm(joint_recipe(config))
        return self.pool

    def close(self) -> None:
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    def __enter__(self) -> 'EarlyPool':
        return self

    def __exit__(self, *exc) -> None:
        self.close()
