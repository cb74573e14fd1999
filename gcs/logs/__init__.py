"""Flight logs and what is read from them: tlog, recorder and report, map pictures, replay."""
