"""How long a solve may run, defined once (no environment read here: the worker's and the API's settings take
their defaults from these and pass the limit in).

| name                 | meaning                                                              | unit |
|----------------------|----------------------------------------------------------------------|------|
| DEFAULT_TIME_LIMIT_S | wall time of one whole solve (every start and every grid), then stop | s    |
| TIMEOUT_MARGIN_S     | kept between that limit and the job queue's timeout: a first compile | s    |
|                      | of the generated C code (about 10 s) and storing the result          |      |
"""

DEFAULT_TIME_LIMIT_S = 300.0
TIMEOUT_MARGIN_S = 30.0
