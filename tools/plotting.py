"""What td3sim's plot tools share: matplotlib without a display, or a clear error without it."""
import sys


def pyplot(tool):
    """matplotlib.pyplot on the Agg backend, or None after one error line naming `tool`."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"{tool}: error: python3-matplotlib is missing (tools/setup.sh --report)",
              file=sys.stderr)
        return None
    return plt
