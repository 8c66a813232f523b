"""The paper's experiments (section III) and their tables: repetitions over seeds on any
Executor (resumable sweeps, the exploration cache), III-A's success count, Table I, III-C's
inference, the learning curve, and the report. One run of each stage is
:mod:`drake_mmimit.pipelines`."""
