"""Energy terms: small pure functions of a :class:`~energymin.profile.Profile`.

Each module holds one term.  ``energy(profile, ...)`` evaluates it (pN nm)
and ``term(...)`` binds its parameters, returning a function of the profile
alone, so that a scene composes only the terms it asks for.
"""
