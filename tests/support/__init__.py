"""The one test harness: real redis-server, RQ worker and API processes for every test tier and for bench/."""
