"""Model-file variants for the FE tests."""


def model_variant(model, **sections):
    """A copy of ``model`` with whole sub-tables updated (mesh/geometry variants), no
    ``[update]`` table."""
    data = model.model_dump()
    for section, values in sections.items():
        data[section].update(values)
    data["update"] = None
    return type(model).model_validate(data)
