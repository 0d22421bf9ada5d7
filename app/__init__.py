"""insitu: teach a socially assistive robot in situ, live."""

__version__ = "0.1.0"
