"""Engine drivers: scene file -> engine input -> run -> contact snapshots."""
