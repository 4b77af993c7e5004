"""What a measured record says of where and how it was taken (servo demo, servo bench rt): the date, the
machine, the commit and the command, the top-level fields tools/measurements heads each table with."""
import datetime
import os
import platform
import shlex
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def now():
    return datetime.datetime.now().isoformat(timespec="seconds")


def machine():
    """What a real-time figure depends on: the CPUs, the kernel and how busy the machine was at the start."""
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    return (f"{platform.node()} ({os.cpu_count()} CPUs, {platform.machine()}), kernel {platform.release()}"
            + (f", load average {load:.2f} at the start" if load is not None else ""))


def commit():
    r = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"], capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else ""


def servo_command(words, args):
    """The command as a user types it: `./servo WORDS..` then the tool's own arguments, quoted for a shell."""
    return shlex.join(["./servo", *words, *args])
