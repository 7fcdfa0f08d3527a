"""Navigation mapping: the four-view datasets (``views``, ``dataset``), the view mapper
(``mapper``: ResNet18 + max over facing views) and its training estimator (``flips``), scoring
scene by scene (``scoring``), the Classical and depth baselines (``classical``, ``depth``), the
int8 trunk (``quantize``), probes (``probe``, ``visibility``) and the rendering pools
(``pool``)."""
