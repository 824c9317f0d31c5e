"""The application layer: resolve a scenario (vehicle, profile, world, options), fly it and
compute its summary (:mod:`.run`). Everything that runs missions — the command line, the
experiments, the public API — goes through here."""
