"""The app: what runs the core for a person at a terminal or a campaign.

Loading scenario and stack files (``config``), the kinematic simulation (``simulate``, a loop
over :meth:`taskqp.Controller.step`), its time series (``result``), ``metrics``, the Rerun
``recording``, ``plots``, the paper ``report``, the randomised ``sweep``, the process ``pool``,
``progress``, the kernel ``warmup`` and the ``cli``. The core (everything of taskqp outside this
package) never imports it: ``lint-imports`` checks that in CI.
"""
