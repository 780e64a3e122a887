# python -m sparsevis.evaluate policy=checkpoint checkpoint=PATH (the default): the policy,
# its env config and its sensor pipeline come from the checkpoint (sparsevis.policy).
defaults: [checkpoint_schema, _self_]   # the schema: sparsevis/schema/
kind: checkpoint
