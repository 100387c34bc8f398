// The relbeh extension: starts `relbeh lsp` (stdio) for relbeh documents.
'use strict';
const vscode = require('vscode');
const { LanguageClient } = require('vscode-languageclient/node');

let client;

function activate(context) {
  const [command, ...args] = vscode.workspace.getConfiguration('relbeh').get('server.command');
  client = new LanguageClient(
    'relbeh',
    'relbeh language server',
    { command, args },
    { documentSelector: [{ language: 'relbeh' }] },
  );
  context.subscriptions.push({ dispose: () => client && client.stop() });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

// `languageClient` is for tests (editors/vscode/test): the running client, if any
module.exports = { activate, deactivate, languageClient: () => client };
