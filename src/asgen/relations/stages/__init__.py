"""The stages of the relations computation, one module each, run once in order by ``compute``.

``prepare`` (``relations.prepared``) -> ``frame`` -> ``contacts`` -> ``deformations`` ->
``free`` -> ``motions`` -> ``insertion`` -> ``support``. Each stage is one function that takes
the prepared assembly (which holds the options and the resolved tolerances) and the records
of the stages before it, and returns its own record; none changes what it is given.
"""
