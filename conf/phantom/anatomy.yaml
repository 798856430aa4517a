# A generated anatomy of one of four kinds (Y forks, side branches, an arch, a tortuous
# vessel), seed % 4 picking which: phantom=anatomy phantom.name=anat<seed>. The mixed sets
# mixed_train (anat1000-1031), mixed_val (anat2000-2007) and mixed_test (anat3000-3023)
# keep the targets the scripted expert reached at certification (docs/anatomies.md).
defaults:
  - /schema/phantom/phantom@_here_

name: anat1000
