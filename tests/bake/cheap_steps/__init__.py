"""Two bake steps that run in milliseconds, for the race and publish tests: they exercise the
step runner, the cache, the lock and the publish without Blender or Cycles."""
