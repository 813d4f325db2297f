"""Run a command and write its peak RSS (KiB) to a file: python peak_rss_launcher.py OUT CMD...

Linux carries a process's resident high-water mark across fork and exec: a command started
straight from the test process would report at least the test process's own size. Started from
this small fresh interpreter instead, it reports its own peak (tests/peak_rss.py).
"""

import os
import sys

out, cmd = sys.argv[1], sys.argv[2:]
pid = os.fork()
if pid == 0:
    os.execvp(cmd[0], cmd)
_, status, usage = os.wait4(pid, 0)
with open(out, "w") as f:
    f.write(str(usage.ru_maxrss))
sys.exit(os.waitstatus_to_exitcode(status))
