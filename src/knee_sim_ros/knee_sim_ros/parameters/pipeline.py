"""The pipeline settings as declared ROS parameters, shared by contact_node and wear_node."""
from dataclasses import fields

from knee_wear_core.errors import InputError
from knee_wear_core.run.pipeline import PARAMETERS, PipelineConfig

from .declared import declare, refuse_undeclared, value


def declare_pipeline(node, own=()) -> PipelineConfig:
    """Declare every pipeline parameter (read-only: they define the experiment) and validate them;
    then the node's own (declare's arguments, read-only), then refuse any override of a name
    not declared (params.refuse_undeclared).

    A refused value destroys the node before the error goes up: a node refused in a running
    context (a test, an in-process graph) leaves no publisher or participant entity behind."""
    try:
        for f in fields(PipelineConfig):
            description, low, high = PARAMETERS[f.name]
            declare(node, f.name, f.default, description, low, high, read_only=True)
        config = PipelineConfig.from_mapping({f.name: value(node, f.name) for f in fields(PipelineConfig)})
        for arguments in own:
            declare(node, *arguments, read_only=True)
        refuse_undeclared(node)
        return config
    except InputError:
        node.destroy_node()
        raise


def surface_topic(surface: str, leaf: str, group: str = 'contact') -> str:
    return f'/knee_sim/{group}/{surface}/{leaf}'
