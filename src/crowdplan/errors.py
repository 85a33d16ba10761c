"""The one base class of every error crowdplan reports to users in one line."""


class CrowdplanError(ValueError):
    """A problem with the user's input (config, scenario, action, checkpoint, run folder)."""
